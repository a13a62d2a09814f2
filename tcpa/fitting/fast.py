"""The fast fit route: a scrambled Sobol multistart in the bounds, then a bounded least-squares
polish of the best starts (scipy ``least_squares``, trust-region reflective)."""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

from .objective import CaseFit, Objective, _finish


def fit_fast(
    obj: Objective, seed: int = 0, starts: int = 24, polish: int = 3, extra_starts: list[dict[str, float]] | None = None
) -> CaseFit:
    """Sobol multistart, then bounded least squares from the best ``polish`` starts.

    ``extra_starts`` (parameter dicts, e.g. the first-order case's optimum with the
    second-order constants at zero) join the multistart, so a case never fits worse than a
    case it contains.
    """
    t0 = time.perf_counter()
    k = len(obj.names)
    m = int(2 ** math.ceil(math.log2(max(starts, 2))))
    U = qmc.Sobol(d=k, scramble=True, seed=seed).random(m)
    for ps in extra_starts or []:
        U = np.vstack([obj.unit(ps), U])
    best = None
    for i in _best_starts(obj, U, polish):
        sol = least_squares(
            obj.residuals,
            U[i],
            bounds=(0.0, 1.0),
            method="trf",
            x_scale=1.0,
            diff_step=1e-7,
            xtol=1e-12,
            ftol=1e-12,
            gtol=1e-12,
            max_nfev=200,
        )
        f = float(np.sum(sol.fun**2))
        if best is None or f < best[0]:
            best = (f, sol.x)
    return _finish(obj, "fast", obj.params(best[1]), t0)


def _best_starts(obj: Objective, U: np.ndarray, polish: int) -> np.ndarray:
    """The ``polish`` starts of lowest objective, in order (ties by position), as from the value
    of every start, but computing the exact value only where it can matter: every start gets a
    lower bound (:meth:`Objective.lower_bound`, one path solve), and exact values are computed in
    increasing order of bound until ``polish`` of them are at most the next bound (the starts left
    cannot be among the best: their values are at least their bounds)."""
    bounds = np.array([obj.lower_bound(obj.params(u)) for u in U])
    vals = np.full(len(U), np.inf)
    for i in np.argsort(bounds, kind="stable"):
        done = np.sort(vals[np.isfinite(vals)])
        if done.size >= polish and bounds[i] > done[polish - 1]:
            break
        vals[i] = obj.value(obj.params(U[i]))
    return np.argsort(vals, kind="stable")[:polish]
