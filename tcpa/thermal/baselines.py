"""The first-order linear baseline of a Joule-heated muscle: a time constant and a gain from the
electrical power to what is recorded (the model control work identifies: Yip and Niemeyer, "On
the control and properties of supercoiled polymer artificial muscles", IEEE Trans. Robotics 33,
2017),

    tau dy/dt = K P(t) - (y - y_0),

``y_0`` the run's value before the input comes on. The input is held over each sample, so each
step is exact: ``y_{i+1} = y_ss + (y_i - y_ss) exp(-dt/tau)``, ``y_ss = y_0 + K P_i``. One
``(K, tau)`` is fitted to every fitted run at once; it is what any richer model must beat on
held-out inputs (the specification, section 14). It has one time constant for heating and cooling alike.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares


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
    y = np.empty(t.size)
    y[0] = y0
    decay = np.exp(-np.diff(t) / tau)
    for i in range(t.size - 1):
        ss = y0 + K * P[i]
        y[i + 1] = ss + (y[i] - ss) * decay[i]
    return y


def fit_linear(records, quantity: str, R_0: float) -> dict:
    """``K`` [unit/W] and ``tau`` [s] fitted to ``records`` (weighted by each run's noise), with
    the weighted residual sum, the number of samples and parameters."""
    runs = [(r, electrical_power(r, R_0), baseline_value(r, quantity)) for r in records]
    steady = [
        (float(np.median(r.values[quantity][-5:])) - y0) / max(P.max(), 1e-300) for r, P, y0 in runs
    ]  # a first guess: the end value over the peak power

    def resid(q):
        K, tau = q[0], math.exp(q[1])
        out = []
        for r, P, y0 in runs:
            s = max(r.noise.get(quantity, 0.0), 1e-12 * max(np.ptp(r.values[quantity]), 1e-300))
            out.append((simulate_linear(r.time, P, y0, K, tau) - r.values[quantity]) / s)
        return np.concatenate(out)

    span = max(r.time[-1] - r.time[0] for r, _, _ in runs)
    best = None
    for tau0 in (span / 30, span / 8, span / 2):
        sol = least_squares(resid, [float(np.median(steady)), math.log(tau0)], method="lm", xtol=1e-12, ftol=1e-12)
        if best is None or sol.cost < best.cost:
            best = sol
    n = int(best.fun.size)
    return {
        "K": float(best.x[0]),
        "tau_s": math.exp(best.x[1]),
        "rss": float(np.sum(best.fun**2)),
        "n": n,
        "k": 2,
        "aic": n * math.log(max(float(np.sum(best.fun**2)), 1e-300) / n) + 4,
    }


def predict_linear(record, quantity: str, R_0: float, fit: dict) -> np.ndarray:
    return simulate_linear(
        record.time, electrical_power(record, R_0), baseline_value(record, quantity), fit["K"], fit["tau_s"]
    )
