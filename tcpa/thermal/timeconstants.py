"""Heating and cooling time constants of a response, each from an exponential fitted to its own
segment: ``y(t) = y_end + (y_start - y_end) exp(-(t - t_0)/tau)`` over the on segment (heating)
and over the off segment after it (cooling). A first-order linear system has one time constant
for both; a muscle whose force falls faster on cooling than it rises on heating does not."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares


def exponential_tau(t: np.ndarray, y: np.ndarray) -> float:
    """The time constant [s] of ``a + b exp(-(t - t[0])/tau)`` fitted to ``(t, y)`` by least
    squares (NaN when the segment is too short, flat or not exponential-like)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    ok = np.isfinite(y)
    t, y = t[ok], y[ok]
    if t.size < 5 or np.ptp(y) == 0:
        return math.nan
    span = t[-1] - t[0]
    # Start from the 63 % crossing of the change from the first to the last sample.
    frac = (y - y[0]) / (y[-1] - y[0])
    k = np.flatnonzero(frac >= 1 - math.exp(-1))
    tau0 = max(t[k[0]] - t[0], span / 50) if k.size else span / 3
    scale = np.ptp(y)

    def resid(q):
        a, b, log_tau = q
        return (a + b * np.exp(-(t - t[0]) / math.exp(log_tau)) - y) / scale

    sol = least_squares(resid, [y[-1], y[0] - y[-1], math.log(tau0)], method="lm", xtol=1e-12, ftol=1e-12)
    tau = math.exp(sol.x[2])
    return tau if sol.success and tau < 20 * span else math.nan


def heating_cooling(t, y, t_on: float, t_off: float | None) -> dict:
    """``heating_s``, ``cooling_s`` (NaN without an off segment), their ratio ``heating/cooling``
    and a ``note`` saying what could not be measured."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    end_on = t_off if t_off is not None else math.inf
    heat = exponential_tau(t[(t >= t_on) & (t < end_on)], y[(t >= t_on) & (t < end_on)])
    note = ""
    if t_off is None:
        cool, note = math.nan, "no off segment: heating time constant only"
    else:
        cool = exponential_tau(t[t >= t_off], y[t >= t_off])
        if not math.isfinite(cool):
            note = "the off segment is too short or flat for a cooling time constant"
    if not math.isfinite(heat):
        note = (note + "; " if note else "") + "the on segment is too short or flat for a heating time constant"
    return {"heating_s": heat, "cooling_s": cool, "ratio_heating_over_cooling": heat / cool, "note": note}
