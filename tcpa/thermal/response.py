"""The muscle heated in time, open loop: the heat input, the lumped thermal model, and the
load's quasi-static equilibrium at every step (the specification, section 13).

The heat input (``[actuation]``: a current, voltage or power profile, a bath-temperature profile,
or a prescribed fibre temperature) drives the lumped thermal model of :mod:`.thermal`; the
rigidities see the temperature through the scene's time effects (the softening lag); and at every
time step the muscle is in equilibrium at that temperature against its load (:mod:`.loads`: the
same solver as the static stages, warm-started from the previous step along the time path).
Each step has its status.

Linearised mechanics. Around an operating point the equilibrium force at a held strain is
``F = F_0 + k (e - e_0) + c (T - T_0)`` with ``k = dF/de`` and ``c = dF/dT`` (finite differences of
the equilibrium, :func:`linearise`): with the thermal model this is the first-order model of Yip
and Niemeyer (2017), ``C_th dT/dt = P - lambda (T - T_amb)``, ``F = k x + b dx/dt + c (T - T_amb)``
with ``b = 0`` (the mechanics here is quasi-static: no damping).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd

from tcpa.errors import InputError, TcpaWarning
from tcpa.physics.model import build_model
from tcpa.solver import equilibrium
from tcpa.solver.status import Status
from tcpa.thermal.loads import Load, resolve
from tcpa.thermal.lumped import Lumped, lumped_for, surface_area
from tcpa.thermal.state import carry


def input_profile(a, t: np.ndarray) -> np.ndarray:
    """The input level held over each step (evaluated at the step's start)."""
    t = np.asarray(t, dtype=float)
    off = a.offset
    if a.profile == "csv":
        df = pd.read_csv(a.csv, comment="#")
        col = {
            "current": "current_A",
            "voltage": "voltage_V",
            "power": "power_W",
            "bath": "temperature_C",
            "temperature": "temperature_C",
        }[a.input]
        if "time_s" not in df or col not in df:
            raise InputError(f"actuation.csv = {a.csv!r}: needs columns time_s and {col}")
        if a.input == "power" and (df[col] < 0).any():
            i = int(np.flatnonzero(df[col].to_numpy(float) < 0)[0])
            raise InputError(
                f"actuation.csv = {a.csv!r}, data row {i + 1}: power_W = {df[col].iloc[i]:g}; "
                "Joule heating cannot be negative"
            )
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
    raise InputError(f"actuation.profile = {a.profile!r}")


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
        lump = Lumped(lump.C_th, a.bath_h * surface_area(scene), lump.R_0, lump.beta, lump.T_0)
    # Python floats step by step (numpy scalars cost several times more per operation; the
    # values are the same).
    times, inputs, amb = t.tolist(), np.asarray(u, dtype=float).tolist(), float(a.ambient)
    Ts, Ps = [amb], [0.0] * n
    step = lump.step
    for i in range(n - 1):
        dt = times[i + 1] - times[i]
        if a.input == "current":
            Tn, Ps[i] = step(Ts[i], dt, current=inputs[i], T_amb=amb)
        elif a.input == "voltage":
            Tn, Ps[i] = step(Ts[i], dt, voltage=inputs[i], T_amb=amb)
        elif a.input == "power":
            Tn, Ps[i] = step(Ts[i], dt, power=inputs[i], T_amb=amb)
        else:  # bath: the ambient follows the profile
            Tn, _ = step(Ts[i], dt, power=0.0, T_amb=inputs[i])
        Ts.append(Tn)
    T[:] = Ts
    P[:] = Ps
    return T, P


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

    out = dict(
        time_constant_s=cross(1 - math.exp(-1), on, t_on, y0),
        rise_10_90_s=cross(0.9, on, t_on, y0) - cross(0.1, on, t_on, y0),
        steady_change=float(dy),
    )
    if t_off is not None and (t >= t_off).sum() > 2:
        off = t >= t_off
        idx = np.flatnonzero(off)
        v = (yss - y[idx]) / dy  # fraction recovered
        k = np.flatnonzero(v >= 0.9)
        out["recovery_90_s"] = float(t[idx[k[0]]] - t_off) if k.size else math.nan
    else:
        out["recovery_90_s"] = math.nan
    return out


def temperature_checks(model, t, temperatures: dict) -> tuple[np.ndarray, list[str]]:
    """Which steps use a temperature outside the material's range (where a rigidity that must be
    positive is not), and the warnings: the first step outside, and the first time the fibre
    passes its annealing and its melting temperature (``[material]``). ``temperatures`` names
    every temperature a step uses: the fibre's, the one the rigidities see, a bath's, a
    prescribed one."""
    outside = np.zeros(np.shape(t), dtype=bool)
    notes = []
    lo, hi = model.material_range()
    for name, T in temperatures.items():
        bad = model.outside_range(T)
        if bad.any() and not outside.any():
            i = int(np.flatnonzero(bad)[0])
            notes.append(
                f"at t = {t[i]:.4g} s the {name} temperature {T[i]:.4g} C is outside the material's range "
                f"({lo:.4g} .. {hi:.4g} C, where every rigidity is positive): {int(bad.sum())} steps have "
                "no equilibrium (status 'outside the material's range')"
            )
        outside |= bad
    m = model.scene.material
    T = temperatures["fibre"]
    for what, limit in (("annealing", m.anneal_temperature), ("melting", m.melt_temperature)):
        over = np.flatnonzero(T > limit)
        if over.size:
            notes.append(
                f"the fibre passes its {what} temperature ({limit:g} C) at t = {t[over[0]]:.4g} s "
                f"(it reaches {np.max(T):.4g} C): the model does not describe it there"
            )
    return outside, notes


def ceiling_temperature(scene, ceiling: str) -> float:
    """The hottest fibre temperature [C] a trajectory may reach: ``"melt"`` (a simulation) or
    ``"anneal"`` (a fit or a prediction: past it the fibre's twist is reset)."""
    m = scene.material
    return {"melt": m.melt_temperature, "anneal": m.anneal_temperature}[ceiling]


def mark_past(status: np.ndarray, T: np.ndarray, limit: float) -> np.ndarray:
    """Status 8 (outside the material's range) at the steps whose fibre temperature passes
    ``limit`` [C]; the values are kept (what the model would say), the status says not to
    trust them."""
    return np.where(np.asarray(T) > limit, Status.OUTSIDE_RANGE, status).astype(np.int8)


def mark_outside(res: dict, outside: np.ndarray) -> None:
    """No equilibrium is claimed at the steps outside the material's range."""
    if outside.any():
        res["status"] = np.where(outside, Status.OUTSIDE_RANGE, res["status"]).astype(np.int8)
        for k in ("strain", "force"):
            res[k] = np.where(outside, np.nan, res[k])
        res["stable"] = res["stable"] & ~outside


def run(scene, t: np.ndarray | None = None, u: np.ndarray | None = None, load: Load | None = None) -> dict:
    """The open-loop time response: input, temperature, the temperature the rigidities see (time
    effects, e.g. the softening lag), power, and the load's strain, force, status and stability;
    ``warnings``: where a temperature leaves the material's range or passes its annealing or
    melting temperature (each also issued as a RuntimeWarning)."""
    a = scene.actuation
    t = np.linspace(0.0, a.duration, a.steps) if t is None else t
    u = input_profile(a, t) if u is None else u
    T, P = thermal_path(scene, t, u)
    model = build_model(scene)
    T_eff = model.effective_temperature(T, t)
    m = carry(scene, resolve(scene, load), t, T, T_eff, model)
    temps = {"fibre": T, "softening (lagged)": T_eff}
    if a.input in ("bath", "temperature"):
        temps[a.input] = np.asarray(u, dtype=float)
    outside, notes = temperature_checks(model, t, temps)
    mark_outside(m, outside)
    m["status"] = mark_past(m["status"], T, ceiling_temperature(scene, "melt"))
    for n in notes:
        warnings.warn(n, TcpaWarning, stacklevel=2)
    return {"time": t, "input": u, "temperature": T, "temperature_eff": T_eff, "power": P, **m, "warnings": notes}


def cycle_energetics(scene, res: dict, load: Load | None = None) -> dict:
    """Over the last full period of a periodic input: mechanical work of the load [J]
    (:meth:`~tcpa.thermal.loads.Load.work`: F L (e_max - e_min) for a load that moves), electrical energy [J] and
    their ratio."""
    a = scene.actuation
    t = res["time"]
    if a.profile not in ("square", "sine") or t[-1] - a.t_on < a.period:
        return {}
    last = t >= t[-1] - a.period
    work = resolve(scene, load).work(res["strain"][last], res["force"][last], scene.muscle_length)
    dt = np.diff(t[last])
    energy = float(np.sum(res["power"][last][:-1] * dt))
    return dict(
        work_per_cycle_J=work,
        electrical_energy_per_cycle_J=energy,
        efficiency=work / energy if energy > 0 else math.nan,
    )


def frequency_response(scene, frequencies, cycles: int = 8, per_cycle: int = 200, load: Load | None = None) -> dict:
    """Amplitude of what the load records (strain or force) under a sine input at each frequency
    [Hz], after ``cycles - 2`` cycles of settling, and the -3 dB bandwidth against the lowest
    frequency."""
    load = resolve(scene, load)
    key = load.recorded
    amps = []
    for f in frequencies:
        period = 1.0 / f
        sc = scene.with_values(
            {
                "actuation.profile": "sine",
                "actuation.period": period,
                "actuation.t_on": 0.0,
                "actuation.t_off": None,
                "actuation.duration": cycles * period,
                "actuation.steps": cycles * per_cycle + 1,
            }
        )
        res = run(sc, load=load)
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
    return {"frequency_Hz": np.asarray(frequencies, float), "amplitude": amps, "bandwidth_3dB_Hz": bw, "recorded": key}


def linearise(scene, strain: float, T0: float, dT: float = 0.5, de: float = 1e-4) -> dict:
    """k = dF/de [N] and c = dF/dT [N/C] of the held-strain equilibrium force (central differences)."""
    sc = scene.with_values({"boundary.axial": "displacement"})
    F = lambda e, T: float(equilibrium(sc, T, strain=e).force)  # noqa: E731
    return {
        "F0": F(strain, T0),
        "k": (F(strain + de, T0) - F(strain - de, T0)) / (2 * de),
        "c": (F(strain, T0 + dT) - F(strain, T0 - dT)) / (2 * dT),
    }
