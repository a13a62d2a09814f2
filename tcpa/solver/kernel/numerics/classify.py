"""The status of a solve (:class:`tcpa.solver.status.Status`), at a point and along a path."""

import math

from numba import njit

from tcpa.solver.kernel.numerics.constants import (
    FLAT,
    HALF_PI,
    RUNAWAY,
    S_CONVERGED,
    S_FOLD,
    S_INADMISSIBLE,
    S_LIMIT_POINT,
    S_NO_CONVERGENCE,
    S_STRAIGHTENED,
    STRAIGHT,
)
from tcpa.solver.kernel.numerics.jit import INNER


@njit(forceinline=True, **INNER)
def classify(conv, a, l, ti, y1):
    """The status of a solve that ended at helix (a, l, ti), y1 = l / l_0; ``conv``: the balance
    equations met the tolerance there."""
    fin = math.isfinite(a) and math.isfinite(l) and math.isfinite(ti)
    admissible = a > 0.0 and a < HALF_PI - STRAIGHT and l > 0.0 and fin
    if conv:
        st = S_CONVERGED if admissible else S_INADMISSIBLE
    else:
        st = S_NO_CONVERGENCE
        # Pushed out of the domain (alpha -> 0, l -> 0): no admissible helix.
        if a <= FLAT or not math.isfinite(l) or l <= 0.0:
            st = S_INADMISSIBLE
    # Run off toward the straight rod (l without bound, or alpha at pi/2): say so.
    if (not conv or not admissible) and not math.isnan(y1) and (a >= HALF_PI - STRAIGHT or y1 > RUNAWAY):
        st = S_STRAIGHTENED
    return st


@njit(forceinline=True, **INNER)
def path_status(st, conv, neg, prev_conv, run, prev_ok, seen, prev_okc, prev_neg):
    """The status of a point along a path and the path's new state: (status, this point
    converged, converged points in a row up to it, its status CONVERGED, a limit point met on the
    path, it converged or is past a fold, its number of negative eigenvalues). The state of the
    previous point comes in the same order."""
    run = run + 1 if conv else 0
    prev_conv = conv
    ok_st = st == S_CONVERGED
    # A warm start that fails where its predecessor converged: the path reached a limit load (a
    # fold); beyond it a converged point may be on another branch.
    limit = (not ok_st) and prev_ok
    seen = seen or limit
    if not ok_st and seen:
        st = S_LIMIT_POINT
    if ok_st and seen and not limit:
        st = S_FOLD
    okc = st == S_CONVERGED or st == S_FOLD
    # A change in the number of negative eigenvalues between neighbours: a fold or branch point.
    if okc and prev_okc and neg != prev_neg:
        st = S_FOLD
    return st, prev_conv, run, ok_st, seen, okc, neg
