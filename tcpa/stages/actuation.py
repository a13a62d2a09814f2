"""simulate-actuation and fit-thermal: the muscle heated in time, quasi-statically.

The heat input (``[actuation]``: a current, voltage or power profile, a bath-temperature profile,
or a prescribed fibre temperature) drives the lumped thermal model of :mod:`tcpa.thermal`; the
softening rigidities follow the temperature with the lag of ``model.softening_lag``; and at every
time step the muscle is in equilibrium at that temperature (the same solver as the static
stages, warm-started from the previous step along the time path) against its load: a constant
force (isobaric), a spring (the force rises as the muscle contracts), or a held length
(isometric, force out). Each step has its status.

Control (``control=``): a PID on strain or force with a target, feedforward from the static model
(target -> temperature -> steady power), anti-windup (the integral is frozen while the output is
saturated), and a temperature guard: the power of each step is capped at the exact value that
brings the fibre to ``actuation.max_temperature`` at the step's end, so the fibre never exceeds it.

Linearised mechanics. Around an operating point the equilibrium force at a held strain is
``F = F_0 + k (e - e_0) + c (T - T_0)`` with ``k = dF/de`` and ``c = dF/dT`` (finite differences of
the equilibrium, :func:`linearise`): with the thermal model this is the first-order model of Yip
and Niemeyer (2017), ``C_th dT/dt = P - lambda (T - T_amb)``, ``F = k x + b dx/dt + c (T - T_amb)``
with ``b = 0`` (the mechanics here is quasi-static: no damping).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..results import Dataset, write_result
from ..solver import Status, equilibrium
from ..thermal import Lumped, lagged, lumped_for
from .common import StageResult, output_path


def input_profile(a, t: np.ndarray) -> np.ndarray:
    """The input level held over each step (evaluated at the step's start)."""
    t = np.asarray(t, dtype=float)
    off = a.offset
    if a.profile == "csv":
        import pandas as pd

        df = pd.read_csv(a.csv, comment="#")
        col = {"current": "current_A", "voltage": "voltage_V", "power": "power_W", "bath": "temperature_C",
               "temperature": "temperature_C"}[a.input]
        if "time_s" not in df or col not in df:
            raise ValueError(f"actuation.csv = {a.csv!r}: needs columns time_s and {col}")
        return np.interp(t, df["time_s"].to_numpy(float), df[col].to_numpy(float))
    on = t >= a.t_on
    if a.t_off is not None:
        on &= t < a.t_off
    if a.profile == "step":
        return np.where(on, off + a.amplitude, off)
    if a.profile == "square":
        phase = ((t - a.t_on) % a.period) / a.period
        return np.where(on & (phase < a.duty), off + a.amplitude, off)
    if a.profile == "ramp":
        return np.where(on, off + a.amplitude * (t - a.t_on), off)
    if a.profile == "sine":
        return np.where(on, off + a.amplitude * np.sin(2 * math.pi * (t - a.t_on) / a.period), off)
    raise ValueError(f"actuation.profile = {a.profile!r}")


def thermal_path(scene, t: np.ndarray, u: np.ndarray, lump: Lumped | None = None):
    """Fibre temperature [C] at every time and the electrical power [W] held over each step."""
    a = scene.actuation
    lump = lumped_for(scene) if lump is None else lump
    n = t.size
    T = np.empty(n)
    P = np.zeros(n)
    if a.input == "temperature":
        return np.asarray(u, dtype=float).copy(), P
    T[0] = a.ambient
    if a.input == "bath":
        area = lump.G / (lumped_for(scene.with_values({"actuation.h": 1.0})).G)  # h A with h = 1: the area
        lump = Lumped(lump.C_th, a.bath_h * area, lump.R_0, lump.beta, lump.T_0)
    for i in range(n - 1):
        dt = t[i + 1] - t[i]
        if a.input == "current":
            T[i + 1], P[i] = lump.step(T[i], dt, current=float(u[i]), T_amb=a.ambient)
        elif a.input == "voltage":
            T[i + 1], P[i] = lump.step(T[i], dt, voltage=float(u[i]), T_amb=a.ambient)
        elif a.input == "power":
            T[i + 1], P[i] = lump.step(T[i], dt, power=float(u[i]), T_amb=a.ambient)
        else:  # bath: the ambient follows the profile
            T[i + 1], _ = lump.step(T[i], dt, power=0.0, T_amb=float(u[i]))
    return T, P


def mechanics(scene, T_eff: np.ndarray, path: bool = True) -> dict:
    """Strain, force and status of the muscle against its load at each temperature (a time path:
    each step warm-started from the previous one)."""
    a = scene.actuation
    pa = 0 if path and T_eff.size > 1 else None
    if a.load == "isometric":
        sc = scene.with_values({"boundary.axial": "displacement"})
        r = equilibrium(sc, T_eff, strain=np.full(T_eff.size, a.strain), path_axis=pa)
        return {"strain": np.where(r.converged, a.strain, np.nan), "force": r.force, "status": r.status,
                "stable": r.stable}
    sc = scene.with_values({"boundary.axial": "force"})
    if a.load == "isobaric":
        r = equilibrium(sc, T_eff, force=np.full(T_eff.size, a.force), path_axis=pa)
        return {"strain": r.strain, "force": np.where(r.converged, a.force, np.nan), "status": r.status,
                "stable": r.stable}
    # A spring: F = F_0 + k L (e_ref - e), e_ref the strain under F_0 at the ambient temperature.
    L = scene.geometry.fiber_length * math.sin(scene.rest_helix()[0])
    e_ref = float(equilibrium(sc, a.ambient, force=a.force).strain)
    kL = a.spring_rate * L

    def g(F):
        r = equilibrium(sc, T_eff, force=F)
        return F - a.force - kL * (e_ref - r.strain), r

    F0 = np.full(T_eff.size, a.force)
    F1 = F0 * 1.05 + 1e-6
    g0, _ = g(F0)
    g1, r = g(F1)
    for _ in range(40):
        with np.errstate(invalid="ignore", divide="ignore"):
            F2 = np.where(g1 != g0, F1 - g1 * (F1 - F0) / (g1 - g0), F1)
        F0, g0 = F1, g1
        F1 = F2
        g1, r = g(F1)
        if np.nanmax(np.abs(g1)) <= 1e-10 * max(1.0, abs(a.force)):
            break
    ok = r.converged & (np.abs(g1) <= 1e-8 * max(1.0, abs(a.force)))
    st = np.where(ok, r.status, np.where(r.converged, Status.NO_CONVERGENCE, r.status)).astype(np.int8)
    return {"strain": np.where(ok, r.strain, np.nan), "force": np.where(ok, F1, np.nan), "status": st,
            "stable": r.stable & ok}


def step_metrics(t, y, t_on: float, t_off: float | None) -> dict:
    """Step-response metrics of a signal y: time constant (63.2 %), 10-90 % rise time, steady
    change, and (after t_off) the time to recover 90 % of the change. The steady value is the one
    at the end of the on-phase: make it several time constants long."""
    t, y = np.asarray(t), np.asarray(y)
    on = (t >= t_on) & (t < (t_off if t_off is not None else np.inf))
    if on.sum() < 3 or not np.isfinite(y[on]).all():
        return dict(time_constant_s=math.nan, rise_10_90_s=math.nan, steady_change=math.nan, recovery_90_s=math.nan)
    y0 = y[np.flatnonzero(on)[0]]
    yss = y[np.flatnonzero(on)[-1]]
    dy = yss - y0

    def cross(frac, mask, start, ref):
        idx = np.flatnonzero(mask)
        v = (y[idx] - ref) / (dy if dy != 0 else np.nan)
        k = np.flatnonzero(v >= frac)
        if k.size == 0:
            return math.nan
        j = idx[k[0]]
        if j == idx[0]:
            return t[j] - start
        f0, f1 = (y[j - 1] - ref) / dy, (y[j] - ref) / dy
        return t[j - 1] + (frac - f0) / (f1 - f0) * (t[j] - t[j - 1]) - start

    out = dict(time_constant_s=cross(1 - math.exp(-1), on, t_on, y0),
               rise_10_90_s=cross(0.9, on, t_on, y0) - cross(0.1, on, t_on, y0), steady_change=float(dy))
    if t_off is not None and (t >= t_off).sum() > 2:
        off = t >= t_off
        idx = np.flatnonzero(off)
        v = (yss - y[idx]) / dy  # fraction recovered
        k = np.flatnonzero(v >= 0.9)
        out["recovery_90_s"] = float(t[idx[k[0]]] - t_off) if k.size else math.nan
    else:
        out["recovery_90_s"] = math.nan
    return out


def run(scene, t: np.ndarray | None = None, u: np.ndarray | None = None) -> dict:
    """The open-loop time response: input, temperature, lagged temperature, power, mechanics."""
    a = scene.actuation
    t = np.linspace(0.0, a.duration, a.steps) if t is None else t
    u = input_profile(a, t) if u is None else u
    T, P = thermal_path(scene, t, u)
    T_eff = lagged(T, t, scene.model.softening_lag)
    m = mechanics(scene, T_eff)
    return {"time": t, "input": u, "temperature": T, "temperature_eff": T_eff, "power": P, **m}


def cycle_energetics(scene, res: dict) -> dict:
    """Over the last full period of a periodic input: mechanical work F L (e_max - e_min) [J],
    electrical energy [J] and their ratio."""
    a = scene.actuation
    t = res["time"]
    if a.profile not in ("square", "sine") or t[-1] - a.t_on < a.period:
        return {}
    last = t >= t[-1] - a.period
    L = scene.geometry.fiber_length * math.sin(scene.rest_helix()[0])
    e = res["strain"][last]
    F = res["force"][last]
    work = float(np.nanmean(F) * L * (np.nanmax(e) - np.nanmin(e))) if a.load != "isometric" else 0.0
    dt = np.diff(t[last])
    energy = float(np.sum(res["power"][last][:-1] * dt))
    return dict(work_per_cycle_J=work, electrical_energy_per_cycle_J=energy,
                efficiency=work / energy if energy > 0 else math.nan)


def frequency_response(scene, frequencies, cycles: int = 8, per_cycle: int = 200) -> dict:
    """Strain (or force) amplitude of a sine input at each frequency [Hz], after ``cycles - 2``
    cycles of settling, and the -3 dB bandwidth against the lowest frequency."""
    a = scene.actuation
    key = "force" if a.load == "isometric" else "strain"
    amps = []
    for f in frequencies:
        period = 1.0 / f
        sc = scene.with_values({"actuation.profile": "sine", "actuation.period": period, "actuation.t_on": 0.0,
                                "actuation.t_off": None, "actuation.duration": cycles * period,
                                "actuation.steps": cycles * per_cycle + 1})
        res = run(sc)
        last = res["time"] >= (cycles - 2) * period
        y = res[key][last]
        amps.append(0.5 * float(np.nanmax(y) - np.nanmin(y)))
    amps = np.array(amps)
    rel = amps / amps[0]
    bw = math.nan
    k = np.flatnonzero(rel < 1 / math.sqrt(2))
    if k.size and k[0] > 0:
        j = k[0]
        # log-log interpolation between the neighbours
        x0, x1 = math.log(frequencies[j - 1]), math.log(frequencies[j])
        y0, y1 = math.log(rel[j - 1]), math.log(rel[j])
        bw = math.exp(x0 + (math.log(1 / math.sqrt(2)) - y0) / (y1 - y0) * (x1 - x0))
    return {"frequency_Hz": np.asarray(frequencies, float), "amplitude": amps, "bandwidth_3dB_Hz": bw}


def linearise(scene, strain: float, T0: float, dT: float = 0.5, de: float = 1e-4) -> dict:
    """k = dF/de [N] and c = dF/dT [N/C] of the held-strain equilibrium force (central differences)."""
    sc = scene.with_values({"boundary.axial": "displacement"})
    F = lambda e, T: float(equilibrium(sc, T, strain=e).force)  # noqa: E731
    return {"F0": F(strain, T0), "k": (F(strain + de, T0) - F(strain - de, T0)) / (2 * de),
            "c": (F(strain, T0 + dT) - F(strain, T0 - dT)) / (2 * dT)}


def _static_map(scene, T_lo: float, T_hi: float, n: int = 61):
    """Strain (or force) of the static model against temperature, for the feedforward."""
    T = np.linspace(T_lo, T_hi, n)
    m = mechanics(scene, T, path=True)
    return T, (m["force"] if scene.actuation.load == "isometric" else m["strain"])


def control(scene, target, *, kp: float, ki: float = 0.0, kd: float = 0.0, on: str | None = None,
            feedforward: bool = True, max_power: float | None = None, t=None) -> dict:
    """Closed loop, step by step: PID (+ feedforward) on strain or force, power out, with the
    temperature guard and anti-windup. ``target`` is a number or an array over the time steps.
    Gains are in W per unit strain (or W per N), W/(unit s), W s/unit."""
    a = scene.actuation
    on = on or ("force" if a.load == "isometric" else "strain")
    t = np.linspace(0.0, a.duration, a.steps) if t is None else t
    n = t.size
    r = np.broadcast_to(np.asarray(target, dtype=float), (n,))
    lump = lumped_for(scene)
    if max_power is None:
        max_power = lump.G * (a.max_temperature - a.ambient) * 5.0
    sign = -1.0 if on == "strain" else 1.0  # heating lowers the strain, raises the held force
    Tm, ym = _static_map(scene, a.ambient, a.max_temperature)
    ok = np.isfinite(ym)
    T = np.empty(n)
    Te = np.empty(n)
    y = np.empty(n)
    P = np.zeros(n)
    st = np.zeros(n, dtype=np.int8)
    T[0] = Te[0] = a.ambient
    integ, prev_e, guard = 0.0, None, 0
    t_r = scene.model.softening_lag
    m0 = mechanics(scene, np.array([Te[0]]), path=False)
    y[0], st[0] = m0[on][0], m0["status"][0]
    for i in range(n - 1):
        dt = t[i + 1] - t[i]
        e = sign * (r[i] - y[i])  # positive: heat more
        de = 0.0 if prev_e is None else (e - prev_e) / dt
        prev_e = e
        ff = 0.0
        if feedforward and ok.sum() > 1:
            order = np.argsort(ym[ok])
            T_ff = float(np.interp(r[i], ym[ok][order], Tm[ok][order]))
            ff = lump.G * (T_ff - a.ambient)
        cmd = ff + kp * e + ki * integ + kd * de
        lim = lump.power_limit(T[i], dt, a.max_temperature, a.ambient)
        p = min(max(cmd, 0.0), max_power)
        if lim < p:
            p = max(lim, 0.0)
            guard += 1
        saturated = p != cmd
        if not (saturated and e * (cmd - p) < 0) and not (saturated and e > 0 and cmd > p) and not (saturated and e < 0 and cmd < p):
            integ += e * dt  # anti-windup: frozen while saturated in the error's direction
        T[i + 1], P[i] = lump.step(T[i], dt, power=p, T_amb=a.ambient)
        Te[i + 1] = T[i + 1] if t_r <= 0 else (T[i + 1] + (Te[i] - T[i + 1]) * math.exp(-dt / t_r))
        m = mechanics(scene, np.array([Te[i + 1]]), path=False)
        y[i + 1], st[i + 1] = m[on][0], m["status"][0]
    err = y - r
    current = np.sqrt(np.maximum(P, 0.0) / np.maximum(lump.resistance(T), 1e-300))
    return {"time": t, "target": np.asarray(r), "measured": y, "temperature": T, "temperature_eff": Te, "power": P,
            "current": current, "status": st, "rms_error": float(np.sqrt(np.nanmean(err**2))),
            "guard_steps": guard, "max_temperature_C": float(np.max(T)), "on": on}


def simulate_actuation(scene, out: str | Path | None = None, *, frequencies=None, control_args: dict | None = None,
                       overwrite: bool = False, command: str | None = None) -> StageResult:
    """The time response of the muscle (open loop, or closed loop with ``control_args``)."""
    if scene.geometry is None:
        raise ValueError("simulate-actuation needs a coiled muscle: the scene has no [geometry] table")
    out = output_path(out, overwrite, "simulate-actuation")
    a = scene.actuation
    t0 = time.perf_counter()
    lump = lumped_for(scene)
    summary: dict = {"thermal_time_constant_s": lump.tau, "heat_capacity_J_per_K": lump.C_th,
                     "loss_conductance_W_per_K": lump.G, "resistance_ohm": lump.R_0,
                     "h_W_per_m2K": lump.G / (math.pi * scene.material.fiber_diameter * scene.geometry.fiber_length),
                     "h_source": "given" if a.h is not None else "natural convection (Churchill-Chu, coil outer diameter)"}
    if control_args:
        res = control(scene, **control_args)
        content = {k: Dataset(res[k], u) for k, u in (("time", "s"), ("target", "-"), ("measured", "-"),
                                                        ("temperature", "C"), ("temperature_eff", "C"),
                                                        ("power", "W"), ("current", "A"), ("status", ""))}
        summary.update(rms_error=res["rms_error"], guard_steps=res["guard_steps"], max_temperature_C=res["max_temperature_C"],
                       controlled=res["on"])
    else:
        res = run(scene)
        content = {k: Dataset(res[k], u) for k, u in (("time", "s"), ("input", a.input), ("temperature", "C"),
                                                        ("temperature_eff", "C"), ("power", "W"), ("strain", "-"),
                                                        ("force", "N"), ("status", ""), ("stable", ""))}
        key = "force" if a.load == "isometric" else "strain"
        if a.profile == "step":
            summary.update({f"temperature_{k}": v for k, v in step_metrics(res["time"], res["temperature"], a.t_on, a.t_off).items()})
            summary.update({f"{key}_{k}": v for k, v in step_metrics(res["time"], res[key], a.t_on, a.t_off).items()})
        summary.update(cycle_energetics(scene, res))
        summary["electrical_energy_J"] = float(np.sum(res["power"][:-1] * np.diff(res["time"])))
        summary["failed_steps"] = int(np.sum(~np.isin(res["status"], [Status.CONVERGED, Status.FOLD])))
    if frequencies is not None:
        fr = frequency_response(scene, frequencies)
        content["frequency_response"] = {"frequency": Dataset(fr["frequency_Hz"], "Hz"),
                                         "amplitude": Dataset(fr["amplitude"], "-" if a.load != "isometric" else "N")}
        summary["bandwidth_3dB_Hz"] = fr["bandwidth_3dB_Hz"]
    summary["wall_time_s"] = time.perf_counter() - t0
    content.update({k: v for k, v in summary.items() if isinstance(v, (int, float, str))})
    path = write_result(out, "simulate-actuation", content, scene=scene, wall_time_s=summary["wall_time_s"],
                        overwrite=overwrite, command=command)
    return StageResult("simulate-actuation", "ok", path, summary=summary, details=res)


def fit_thermal(scene, data_path: str | Path, out: str | Path | None = None, *, overwrite: bool = False,
                command: str | None = None) -> StageResult:
    """Heat capacity C_th [J/K], loss conductance G = h A [W/K] (so tau = C_th/G), the resistance
    coefficient beta [1/C] (current input with temperatures) and the softening lag t_r [s] (with
    strains) from a measured response: CSV ``time_s``, the input (``current_A``, ``voltage_V`` or
    ``power_W``) and ``temperature_C`` and/or ``strain``. Uncertainties: 1 sigma from the Jacobian
    of the least-squares fit, scaled by the residual variance."""
    import pandas as pd
    from scipy.optimize import least_squares

    out = output_path(out, overwrite, "fit-thermal")
    try:
        df = pd.read_csv(data_path, comment="#", encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError, pd.errors.ParserError) as exc:
        raise ValueError(f"{data_path}: cannot be read as a CSV ({exc})") from None
    if "time_s" not in df:
        raise ValueError(f"{data_path}: no column 'time_s'")
    inp = next((c for c in ("current_A", "voltage_V", "power_W") if c in df), None)
    if inp is None:
        raise ValueError(f"{data_path}: needs an input column, one of current_A, voltage_V, power_W")
    has_T, has_e = "temperature_C" in df, "strain" in df
    if not (has_T or has_e):
        raise ValueError(f"{data_path}: needs temperature_C and/or strain")
    t = df["time_s"].to_numpy(float)
    u = df[inp].to_numpy(float)
    kind = {"current_A": "current", "voltage_V": "voltage", "power_W": "power"}[inp]
    base = scene.with_values({"actuation.input": kind})
    lump0 = lumped_for(base)
    names = ["C_th", "G"] + (["beta"] if has_T and kind != "power" else []) + (["t_r"] if has_e else [])
    x0 = {"C_th": lump0.C_th, "G": lump0.G, "beta": max(lump0.beta, 1e-4), "t_r": max(base.model.softening_lag, 0.5)}
    sT = np.nanstd(df["temperature_C"]) if has_T else 1.0
    se = np.nanstd(df["strain"]) if has_e else 1.0
    t0 = time.perf_counter()

    def model(p):
        v = dict(zip(names, p))
        lump = Lumped(v["C_th"], v["G"], lump0.R_0, v.get("beta", lump0.beta), lump0.T_0)
        T, _ = thermal_path(base, t, u, lump)
        outp = {"temperature": T}
        if has_e:
            sc = base.with_values({"model.softening_lag": v["t_r"]})
            outp["strain"] = mechanics(sc, lagged(T, t, v["t_r"]))["strain"]
        return outp

    logged = np.array([n != "beta" for n in names])  # positive quantities on a log scale; beta linear

    def unpack(q):
        return np.where(logged, np.exp(np.where(logged, q, 0.0)), q)

    def resid(q):
        p = unpack(q)
        m = model(p)
        r = []
        if has_T:
            r.append((m["temperature"] - df["temperature_C"].to_numpy(float)) / sT)
        if has_e:
            r.append(np.nan_to_num((m["strain"] - df["strain"].to_numpy(float)) / se, nan=1e3))
        return np.concatenate(r)

    x0["beta"] = lump0.beta
    q0 = np.array([math.log(x0[n]) if lg else x0[n] for n, lg in zip(names, logged)])
    sol = least_squares(resid, q0, method="lm", xtol=1e-12, ftol=1e-12)
    p = unpack(sol.x)
    m = len(sol.fun)
    dof = max(m - len(names), 1)
    s2 = float(np.sum(sol.fun**2)) / dof
    try:
        cov_q = np.linalg.inv(sol.jac.T @ sol.jac) * s2
        sig = np.where(logged, p, 1.0) * np.sqrt(np.diag(cov_q))  # d(exp q) = exp(q) dq
    except np.linalg.LinAlgError:
        sig = np.full(len(names), np.nan)
    params = dict(zip(names, map(float, p)))
    unc = dict(zip(names, map(float, sig)))
    params["tau_s"] = params["C_th"] / params["G"]
    unc["tau_s"] = params["tau_s"] * math.hypot(unc["C_th"] / params["C_th"], unc["G"] / params["G"])
    area = math.pi * scene.material.fiber_diameter * scene.geometry.fiber_length
    params["h_W_per_m2K"], unc["h_W_per_m2K"] = params["G"] / area, unc["G"] / area
    fitted = model(p)
    content = {"params": params, "uncertainty": unc, "time": Dataset(t, "s"), "input": Dataset(u, inp),
               **{f"prediction_{k}": Dataset(v, "C" if k == "temperature" else "-") for k, v in fitted.items()},
               "residual_rms_scaled": float(np.sqrt(s2))}
    path = write_result(out, "fit-thermal", content, scene=scene, inputs={"response": data_path},
                        wall_time_s=time.perf_counter() - t0, overwrite=overwrite, command=command)
    return StageResult("fit-thermal", "converged" if sol.success else f"not converged: {sol.message}", path,
                       params=params, summary={"uncertainty": unc, "names": names})
