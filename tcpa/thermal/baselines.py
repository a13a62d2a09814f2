"""Baselines of a Joule-heated muscle, fitted as carefully as the model: what any richer model
must beat on held-out inputs (the specification, section 14).

- **first order** (the model control work identifies: Yip and Niemeyer, "On the control and
  properties of supercoiled polymer artificial muscles", IEEE Trans. Robotics 33, 2017):
  ``tau dy/dt = K P(t) - (y - y_0)``, one time constant for heating and cooling alike;
- **two time constants (Hammerstein)**: a static gain quadratic in the power, ``g(P) = K_1 P +
  K_2 P^2``, followed by first-order dynamics whose time constant is ``tau_heat`` while the
  response moves away from its rest ``y_0`` and ``tau_cool`` while it returns.

``y_0`` is the run's value before the input comes on. The input is held over each sample, so
each step is exact: ``y_{i+1} = y_ss + (y_i - y_ss) exp(-dt/tau)``, ``y_ss = y_0 + g(P_i)``. One
set of parameters is fitted to every fitted run at once, weighted by each run's noise, by
bounded least squares (each time constant at least the sampling interval and at most twenty
times the record) from several starts at the runs' own scales: the 63 % rise of the on segment,
the decay of the off segment and the on segment's end value. ``K_2`` is fitted only when the
fitted runs hold at least two powers (one power cannot tell a quadratic gain from a linear one).
A parameter that ends on its bound is listed in ``at_bound``: a finding the report states.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import product

import numpy as np
from scipy.optimize import least_squares

from tcpa.thermal.timeconstants import heating_cooling

#: The baselines :func:`fit_baselines` fits, by name.
NAMES = ("first-order", "two-tau")


def electrical_power(record, R_0: float) -> np.ndarray:
    """The power [W] over each sample: the input itself, ``I^2 R_0`` or ``V^2 / R_0``."""
    u = record.input
    return {"power": u, "current": u**2 * R_0, "voltage": u**2 / R_0}[record.kind]


def baseline_value(record, quantity: str) -> float:
    """``y_0``: the mean before the input comes on, else the first sample."""
    y, t = record.values[quantity], record.time
    before = t < record.t_on
    return float(np.mean(y[before])) if before.any() else float(y[0])


def simulate_linear(t, P, y0: float, K: float, tau: float) -> np.ndarray:
    """The exact response of the first-order model to ``P`` held over each sample."""
    return simulate_two_tau(t, P, y0, K, 0.0, tau, tau)


def simulate_two_tau(t, P, y0: float, K1: float, K2: float, tau_heat: float, tau_cool: float) -> np.ndarray:
    """The exact response of the two-time-constant Hammerstein model to ``P`` held over each
    sample: ``tau_heat`` while the target is farther from ``y0`` than the response, else
    ``tau_cool``."""
    t = np.asarray(t, float)
    P = np.asarray(P, float)
    dt = np.diff(t)
    up, down = np.exp(-dt / tau_heat), np.exp(-dt / tau_cool)
    ss = y0 + K1 * P + K2 * P**2
    y = np.empty(t.size)
    y[0] = y0
    for i in range(t.size - 1):
        d = y[i] - ss[i]
        y[i + 1] = ss[i] + d * (up[i] if abs(ss[i] - y0) > abs(y[i] - y0) else down[i])
    return y


@dataclass
class BaselineFit:
    """One baseline fitted to the runs: its parameters (``K`` [unit/W] and ``tau_s``, or ``K1``,
    ``K2`` [unit/W^2], ``tau_heat_s``, ``tau_cool_s``), those on a bound, the weighted residual
    sum, the number of samples and of fitted parameters, AIC, and notes."""

    name: str
    params: dict[str, float]
    at_bound: list[str]
    rss: float
    n: int
    k: int
    success: bool
    notes: list[str] = field(default_factory=list)

    @property
    def aic(self) -> float:
        return self.n * math.log(max(self.rss, 1e-300) / self.n) + 2 * self.k

    def predict(self, record, quantity: str, R_0: float) -> np.ndarray:
        """This baseline's response to the run's input."""
        P, y0 = electrical_power(record, R_0), baseline_value(record, quantity)
        p = self.params
        if self.name == "first-order":
            return simulate_linear(record.time, P, y0, p["K"], p["tau_s"])
        return simulate_two_tau(record.time, P, y0, p["K1"], p["K2"], p["tau_heat_s"], p["tau_cool_s"])


def _scales(runs, quantity: str) -> dict[str, float]:
    """The runs' own scales: sampling interval, record span, the on segment's 63 % rise and
    the off segment's decay (medians over the runs), and the gain ``(y(t_off) - y_0) / P``."""
    dts, spans, heats, cools, gains = [], [], [], [], []
    for r, P, y0 in runs:
        t, y = r.time, r.values[quantity]
        dts.append(float(np.median(np.diff(t))))
        spans.append(float(t[-1] - t[0]))
        tc = heating_cooling(t, y, r.t_on, r.t_off)
        heats.append(tc["heating_s"])
        cools.append(tc["cooling_s"])
        on = (t >= r.t_on) & (t < (r.t_off if r.t_off is not None else math.inf))
        if on.any() and P[on].max() > 0:
            end = np.flatnonzero(on)[-max(1, int(on.sum()) // 20) :]
            rise = 1 - math.exp(-(t[end[-1]] - r.t_on) / heats[-1]) if math.isfinite(heats[-1]) else 1.0
            gains.append((float(np.mean(y[end])) - y0) / float(np.median(P[on])) / max(rise, 0.05))
    span = max(spans)
    fallback = span / 8

    def med(v):
        v = [x for x in v if math.isfinite(x) and x > 0]
        return float(np.median(v)) if v else fallback

    return {
        "dt": min(dts),
        "span": span,
        "heat": med(heats),
        "cool": med(cools),
        "gain": float(np.median(gains)) if gains else 0.0,
    }


def fit_baseline(records, quantity: str, R_0: float, name: str = "first-order") -> BaselineFit:
    """``name`` (``"first-order"`` or ``"two-tau"``) fitted to ``records`` (module docstring)."""
    runs = [(r, electrical_power(r, R_0), baseline_value(r, quantity)) for r in records]
    sc = _scales(runs, quantity)
    peaks = sorted({round(float(P.max()), 12) for _, P, _ in runs})
    two_powers = len(peaks) > 1 and peaks[-1] > 1.05 * max(peaks[0], 1e-300)
    P_max = max(peaks[-1], 1e-300)
    span_y = max(float(np.ptp(r.values[quantity])) for r, _, _ in runs)
    K_hi = 10 * max(abs(sc["gain"]), span_y / P_max)
    tau_lo, tau_hi = math.log(sc["dt"]), math.log(20 * sc["span"])
    two = name == "two-tau"
    names = ["K1", "K2", "tau_heat_s", "tau_cool_s"] if two else ["K", "tau_s"]
    lo = [-K_hi, -K_hi / P_max, tau_lo, tau_lo] if two else [-K_hi, tau_lo]
    hi = [K_hi, K_hi / P_max, tau_hi, tau_hi] if two else [K_hi, tau_hi]
    free = np.ones(len(names), bool)
    notes = []
    if two and not two_powers:
        free[1] = False
        notes.append("one power fitted: K2 = 0 (the gain's curvature needs two powers)")

    def full(q):
        x = np.zeros(len(names))
        x[free] = q
        return x

    def resid(q):
        x = full(q)
        out = []
        for r, P, y0 in runs:
            y = r.values[quantity]
            s = max(r.noise.get(quantity, 0.0), 1e-12 * max(np.ptp(y), 1e-300))
            if two:
                m = simulate_two_tau(r.time, P, y0, x[0], x[1], math.exp(x[2]), math.exp(x[3]))
            else:
                m = simulate_linear(r.time, P, y0, x[0], math.exp(x[1]))
            out.append((m - y) / s)
        return np.concatenate(out)

    clip = lambda v, a, b: min(max(v, a + 1e-9 * (b - a)), b - 1e-9 * (b - a))  # noqa: E731
    taus = {sc["heat"], sc["cool"], math.sqrt(sc["heat"] * sc["cool"]), sc["span"] / 30, sc["span"] / 8}
    starts = []
    for th, tcool in product(sorted(taus), repeat=2) if two else ((t, t) for t in sorted(taus)):
        x = [sc["gain"], 0.0, math.log(th), math.log(tcool)] if two else [sc["gain"], math.log(th)]
        starts.append(np.array([clip(v, a, b) for v, a, b in zip(x, lo, hi, strict=True)])[free])
    lo_f, hi_f = np.array(lo)[free], np.array(hi)[free]
    best = None
    for x0 in starts:
        sol = least_squares(resid, x0, bounds=(lo_f, hi_f), method="trf", x_scale=(hi_f - lo_f) / 10, xtol=1e-12)
        if best is None or sol.cost < best.cost:
            best = sol
    assert best is not None
    x = full(best.x)
    width = np.array(hi) - np.array(lo)
    at_bound = [
        n for n, v, a, b, w, f in zip(names, x, lo, hi, width, free, strict=True) if f and min(v - a, b - v) < 1e-4 * w
    ]
    for n in at_bound:
        if n.startswith("tau"):
            edge = (
                "the sampling interval" if abs(x[names.index(n)] - tau_lo) < 1e-4 * (tau_hi - tau_lo) else "20 records"
            )
            notes.append(f"{n} ends on its bound ({edge}): the {name} baseline is a finding, not a fit")
    params = {n: (math.exp(v) if n.startswith("tau") else float(v)) for n, v in zip(names, x, strict=True)}
    rss = float(np.sum(best.fun**2))
    return BaselineFit(name, params, at_bound, rss, int(best.fun.size), int(free.sum()), bool(best.success), notes)


def fit_baselines(records, quantity: str, R_0: float) -> dict[str, BaselineFit]:
    """Every baseline of :data:`NAMES`, fitted to ``records``."""
    return {n: fit_baseline(records, quantity, R_0, n) for n in NAMES}
