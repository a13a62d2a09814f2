"""The fast fit route: a scrambled Sobol multistart in the bounds, then a bounded least-squares
polish of the best starts (scipy ``least_squares``, trust-region reflective)."""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

from tcpa.fitting.objective import CaseFit, Objective, _finish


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
    for i in best_starts(obj, U, polish):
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
            workers=obj.jacobian_map,
        )
        f = float(np.sum(sol.fun**2))
        if best is None or f < best[0]:
            best = (f, sol.x)
    return _finish(obj, "fast", obj.params(best[1]), t0)


def best_starts(obj: Objective, U: np.ndarray, polish: int) -> np.ndarray:
    """The ``polish`` starts of lowest objective, in order (ties by position), as from the value
    of every start, but computing exact values only where they can matter (branch and bound):

    - every start gets a lower bound (:meth:`~tcpa.fitting.objective.Objective.bound`, one path solve), which is its
      value where every point converged on the paths;
    - the others, in increasing order of bound, are computed only as far as needed to show
      that they exceed the ``polish``-th best value known (:meth:`~tcpa.fitting.objective.Objective.value_above`),
      until the next bound exceeds it: the starts left cannot be among the best, their values
      being at least their bounds."""
    bounds, exact = map(np.array, zip(*(obj.bound(obj.params(u)) for u in U), strict=True))
    vals = np.where(exact, bounds, np.inf)
    for i in np.argsort(bounds, kind="stable"):
        if exact[i]:
            continue
        done = np.sort(vals[np.isfinite(vals)])
        cap = done[polish - 1] if done.size >= polish else np.inf
        if bounds[i] > cap:
            break
        v, is_value = obj.value_above(obj.params(U[i]), cap)
        if is_value:
            vals[i] = v
    return np.argsort(vals, kind="stable")[:polish]
