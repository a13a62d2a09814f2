"""Closed-loop control of the muscle in time: PID with feedforward, anti-windup and a temperature
guard, on strain or force, power out.

Each step: the error of what the load records against the target, a feedforward from the static
model (target -> temperature -> steady power, from the equilibria over the temperature range),
the PID command, clipped to ``[0, max_power]``, and capped at the exact power that brings the
fibre to ``actuation.max_temperature`` at the step's end (:meth:`~tcpa.thermal.lumped.Lumped.power_limit`), so the
fibre never exceeds it. Anti-windup: the integral is frozen on every step whose output is
saturated (clipped or capped). The mechanics of each step is the load's quasi-static
equilibrium at the temperature the rigidities see (the scene's time effects).
"""

from __future__ import annotations

import warnings

import numpy as np

from tcpa.errors import InputError, TcpaWarning
from tcpa.physics.model import build_model
from tcpa.solver.status import Status
from tcpa.thermal.loads import Load, resolve
from tcpa.thermal.lumped import lumped_for
from tcpa.thermal.response import temperature_checks

#: Points of the static map of the feedforward over the temperature range.
STATIC_MAP_POINTS = 61


def static_map(scene, load: Load, T_lo: float, T_hi: float, n: int = STATIC_MAP_POINTS):
    """What the load records (strain or force) against temperature at equilibrium."""
    T = np.linspace(T_lo, T_hi, n)
    return T, load.solve(scene, T, path=True)[load.recorded]


class _Feedforward:
    """The steady power that brings the static model to a target (0 without a usable map): the
    map sorted once, interpolated per step."""

    def __init__(self, Tm, ym, G: float, ambient: float, on: bool):
        ok = np.isfinite(ym)
        self.usable = on and ok.sum() > 1
        order = np.argsort(ym[ok])
        self.y, self.T = ym[ok][order], Tm[ok][order]
        self.G, self.ambient = G, ambient

    def __call__(self, r: float) -> float:
        if not self.usable:
            return 0.0
        return self.G * (float(np.interp(r, self.y, self.T)) - self.ambient)


#: Passes of the batched loop before it gives way to the step-by-step one.
MAX_PASSES = 12
#: A pass is accepted when every value the controller saw is within this (relative to the
#: largest measured value, at least 1) of the equilibrium at the temperature of its step.
SEEN_TOL = 1e-13


def _pid_pass(t, r, y0, measure, ff, gains, sign, lump, model, a, max_power):
    """One run of the controller over the time steps: ``measure(i, T_eff)`` is what the load
    records at step ``i`` (where the rigidities see ``T_eff``). Returns the fibre and lagged
    temperatures, the power held over each step, the measured values and the guard count."""
    kp, ki, kd = gains
    n = t.size
    T, Te, y, P = np.empty(n), np.empty(n), np.empty(n), np.zeros(n)
    T[0] = Te[0] = a.ambient
    y[0] = y0
    integ, prev_e, guard = 0.0, None, 0
    for i in range(n - 1):
        dt = t[i + 1] - t[i]
        e = sign * (r[i] - y[i])  # positive: heat more
        de = 0.0 if prev_e is None else (e - prev_e) / dt
        prev_e = e
        cmd = ff(r[i]) + kp * e + ki * integ + kd * de
        lim = lump.power_limit(T[i], dt, a.max_temperature, a.ambient)
        p = min(max(cmd, 0.0), max_power)
        if lim < p:
            p = max(lim, 0.0)
            guard += 1
        if p == cmd:  # anti-windup: the integral is frozen while the output is saturated
            integ += e * dt
        T[i + 1], P[i] = lump.step(T[i], dt, power=p, T_amb=a.ambient)
        Te[i + 1] = model.temperature_step(Te[i], T[i], T[i + 1], dt)
        y[i + 1] = measure(i + 1, Te[i + 1])
    return T, Te, P, y, guard


def _stepwise(scene, load, on, run):
    """The controller with one equilibrium solved per step (the reference)."""
    st = {}

    def measure(i, T_eff):
        m = load.solve(scene, np.array([T_eff]), path=False)
        st[i] = m["status"][0]
        return m[on][0]

    T, Te, P, y, guard = run(measure)
    status = np.array([st.get(i, 0) for i in range(T.size)], dtype=np.int8)
    return T, Te, P, y, guard, status


def _batched(scene, load, on, run, Tm, ym):
    """The same controller, exactly, with the equilibria solved in batches: each pass runs the
    controller on the measured values of the previous pass's temperatures, corrected to first
    order in the temperature change (the static map's slope); the equilibria are then solved at
    the new temperatures in one call. A pass is accepted when every value its controller saw is
    within SEEN_TOL of the equilibrium at its own step's temperature: it is then the trajectory
    of :func:`_stepwise` up to that (tests measure the difference), and the values returned are
    those equilibria. None when no pass is accepted in MAX_PASSES."""
    ok = np.isfinite(ym)
    if ok.sum() < 2:
        return None
    Tk, yk = Tm[ok], ym[ok]
    slope_map = np.gradient(yk, Tk)

    def slope(T):
        return np.interp(T, Tk, slope_map)

    base_T = base_y = base_s = None
    for k in range(MAX_PASSES):
        if base_T is None:
            measure = lambda i, T_eff: float(np.interp(T_eff, Tk, yk))  # noqa: E731
        else:
            measure = lambda i, T_eff, y=base_y, s=base_s, T0=base_T: y[i] + s[i] * (T_eff - T0[i])  # noqa: E731
        T, Te, P, y, guard = run(measure)
        m = load.solve(scene, Te, path=False)
        exact, status = np.asarray(m[on], float), m["status"].astype(np.int8)
        # What the controller saw against the equilibria at its own temperatures.
        gap = np.abs(y[1:] - exact[1:])
        same_nan = np.array_equal(np.isnan(y[1:]), np.isnan(exact[1:]))
        scale = max(1.0, float(np.nanmax(np.abs(exact)))) if np.isfinite(exact).any() else 1.0
        if k > 0 and same_nan and not (gap > SEEN_TOL * scale).any():
            y[1:] = exact[1:]
            return T, Te, P, y, guard, status, k + 1
        s_T = slope(Te)
        base_T, base_y, base_s = Te, exact, np.where(np.isfinite(s_T), s_T, 0.0)
    return None


def control(
    scene,
    target,
    *,
    kp: float,
    ki: float = 0.0,
    kd: float = 0.0,
    on: str | None = None,
    feedforward: bool = True,
    max_power: float | None = None,
    t=None,
    load: Load | None = None,
    method: str = "batched",
) -> dict:
    """Closed loop: PID (+ feedforward) on strain or force, power out, with the temperature guard
    and anti-windup. ``target`` is a number or an array over the time steps. Gains are in W per
    unit strain (or W per N), W/(unit s), W s/unit. ``method`` "batched" (default: the same
    trajectory with the equilibria solved in batches, ``_batched``; step by step when it does
    not settle) or "steps" (one equilibrium per step)."""
    a = scene.actuation
    load = resolve(scene, load)
    model = build_model(scene)
    if model.state_effects:
        raise InputError(
            f"effect {', '.join(e.name for e in model.state_effects)}: the closed loop does not carry "
            f"the state {', '.join(model.state_names)} in time; run it open loop, or switch the effect off"
        )
    on = on or load.recorded
    t = np.linspace(0.0, a.duration, a.steps) if t is None else t
    n = t.size
    r = np.broadcast_to(np.asarray(target, dtype=float), (n,))
    lump = lumped_for(scene)
    if max_power is None:
        max_power = lump.G * (a.max_temperature - a.ambient) * 5.0
    sign = -1.0 if on == "strain" else 1.0  # heating lowers the strain, raises the held force
    Tm, ym = static_map(scene, load, a.ambient, a.max_temperature)
    ff = _Feedforward(Tm, ym, lump.G, a.ambient, feedforward)
    m0 = load.solve(scene, np.array([a.ambient]), path=False)
    y0, st0 = m0[on][0], m0["status"][0]

    def run(measure):
        return _pid_pass(t, r, y0, measure, ff, (kp, ki, kd), sign, lump, model, a, max_power)

    out = _batched(scene, load, on, run, Tm, ym) if method == "batched" else None
    if out is None:
        T, Te, P, y, guard, st = _stepwise(scene, load, on, run)
        method, passes = "steps", 0
    else:
        T, Te, P, y, guard, st, passes = out
    st = st.copy()
    st[0] = st0
    # No equilibrium is claimed where a temperature a step uses leaves the material's range.
    outside, notes = temperature_checks(model, t, {"fibre": T, "softening (lagged)": Te})
    st = np.where(outside, Status.OUTSIDE_RANGE, st).astype(np.int8)
    y = np.where(outside, np.nan, y)
    for note in notes:
        warnings.warn(note, TcpaWarning, stacklevel=2)
    err = y - r
    current = np.sqrt(np.maximum(P, 0.0) / np.maximum(lump.resistance(T), 1e-300))
    return {
        "time": t,
        "target": np.asarray(r),
        "measured": y,
        "temperature": T,
        "temperature_eff": Te,
        "power": P,
        "current": current,
        "status": st,
        "rms_error": float(np.sqrt(np.nanmean(err**2))),
        "guard_steps": guard,
        "max_temperature_C": float(np.max(T)),
        "on": on,
        "warnings": notes,
        "method": method,
        "passes": passes,
    }
