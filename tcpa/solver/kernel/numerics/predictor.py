"""The start of a point: the as-made rest helix, a given start, or, along a path, an
extrapolation of the previous solutions (quadratic from three, the secant from two) by the
steps' ratios."""

from numba import njit

from tcpa.solver.kernel.numerics.constants import A0, CARRY_MAX, L0, LINK0, LS, MAX_STEP_RATIO, MAX_WEIGHT, PRED_BLOCK
from tcpa.solver.kernel.numerics.jit import INNER
from tcpa.solver.kernel.numerics.linalg import newton_step


@njit(forceinline=True, **INNER)
def start(y, y1, y2, p, warm_from_previous, run, given, Y, i, lam, q, imu):
    """The start of point i, in place on y (y1, y2: the solutions before the previous one, for
    the predictor; ``run``: converged points in a row before this one; ``lam, q, imu``: the
    predictor's weights, :func:`block_weights`): from the previous point on a path, from Y[:, i]
    if ``given``, else the as-made rest helix (adapted to the fixed coordinates by the solve)."""
    if warm_from_previous:
        if run >= 2:
            # Extrapolation from the previous solutions along the path coordinate (the steps'
            # ratios, :func:`step_ratio`): quadratic from three, linear (secant) from two. On a
            # smooth path the start is then often within the tolerance, with the carried
            # corrections (:func:`carry`) too.
            if run < 3:
                q = 0.0
            for a in range(3):
                t_, d1 = y[a], y[a] - y1[a]
                y[a] = t_ + lam * d1 + (q * (d1 - (y1[a] - y2[a]) * imu) if q != 0.0 else 0.0)
                y2[a] = y1[a]
                y1[a] = t_
        else:
            for a in range(3):
                y1[a] = y[a]
    elif given:
        y[0], y[1], y[2] = Y[0, i], Y[1, i], Y[2, i]
    else:
        y[0] = p[A0]
        y[1] = p[L0] / p[LS]
        y[2] = p[LINK0] * p[LS]


@njit(forceinline=True, **INNER)
def block_weights(i, hi, b_lo, b_hi, n_steps, PS, SR, PV, VI, WT):
    """Point i's predictor weights (lam, q, 1/mu) of :func:`weights`, for a point with three
    converged predecessors on its path (with two: lam, 0, 0), and the block of points
    b_lo .. b_hi - 1 whose weights the columns of WT (3, PRED_BLOCK) hold: when i is past it, the
    next block's (up to point hi - 1; 1, 0, 0 at a group's steps 0 and 1). The weights depend on
    the inputs only, so they are computed ahead, a block at a time, in a loop of their own (inline,
    point by point, they cost about a tenth of a warm point's time)."""
    if i >= b_hi:
        b_lo, b_hi = i, min(hi, i + PRED_BLOCK)
        prev = 0.0  # the step ratio of the point before
        for m in range(b_lo, b_hi):
            j = m % n_steps
            ratio = step_ratio(PS, SR, PV, VI, m, j) if j >= 2 else 1.0
            if m == b_lo and j >= 3:
                prev = step_ratio(PS, SR, PV, VI, m - 1, j - 1)
            lam, q, imu = weights(ratio, prev if j >= 3 else 0.0)
            WT[0, m - b_lo], WT[1, m - b_lo], WT[2, m - b_lo] = lam, q, imu
            prev = ratio
    c = i - b_lo
    return WT[0, c], WT[1, c], WT[2, c], b_lo, b_hi


@njit(forceinline=True, **INNER)
def weights(lam, back):
    """The predictor for a step ``lam`` times the last one, the last one ``back`` times the one
    before (0: two solutions, the secant): (lam, q, 1 / mu) of Newton's form
    y + lam (y - y1) + q ((y - y1) - (y1 - y2) / mu), mu the step before the last in units of the
    last (q = 0: the secant). A held path (every difference 0) gives y exactly. A last step that
    went back over the one before (``back`` near -1: the path's last three inputs hold two equal
    values, as a temperature that toggles between two readings) has no quadratic through them:
    the secant."""
    if abs(back) < 1.0 / MAX_STEP_RATIO or abs(1.0 + back) < 1.0 / MAX_STEP_RATIO:
        return lam, 0.0, 0.0
    mu = 1.0 / back
    if abs(lam * (lam + 1.0 + mu) * back) > MAX_WEIGHT:  # very uneven steps: the quadratic would
        return lam, 0.0, 0.0  # amplify the solutions' errors (its weight of y1; even steps: 3)
    return lam, lam * (lam + 1.0) / (1.0 + mu), back


@njit(forceinline=True, **INNER)
def step_ratio(PS, SR, PV, VI, i, j):
    """Point i's step along its path (step j of its group, j >= 2) over the step before: the
    projection of the change of its per-step and per-point parameters on their previous change
    (1 for even steps; a held load: 1), within +-MAX_STEP_RATIO."""
    num = den = 0.0
    for k in range(SR.shape[0]):
        a_, b_ = PS[k, j] - PS[k, j - 1], PS[k, j - 1] - PS[k, j - 2]
        num += a_ * b_
        den += b_ * b_
    for k in range(VI.shape[0]):
        a_, b_ = PV[k, i] - PV[k, i - 1], PV[k, i - 1] - PV[k, i - 2]
        num += a_ * b_
        den += b_ * b_
    if not den > 0.0:
        return 1.0
    return min(max(num / den, -MAX_STEP_RATIO), MAX_STEP_RATIO)


@njit(forceinline=True, **INNER)
def carry(y, w, free, nf, A, g, d, full, M):
    """On a path, a point whose predicted start met the tolerance untouched: the path goes on
    from its Newton-corrected helix (not evaluated, not stored: the point's outputs are those of
    its start), so that the predictor's errors do not build up from point to point until one
    needs an iteration. Where the path does not move (the predictor gives the previous helix: a
    load held), nothing is carried and each point repeats the last. A correction that is not
    small (near a fold) is not taken."""
    if nf == 0:
        return
    da, du, dw = newton_step(w, free, nf, A, g, d, full, M)
    if abs(da) <= CARRY_MAX and abs(du) <= CARRY_MAX * y[1] and abs(dw) <= CARRY_MAX * (abs(y[2]) + 0.1):
        y[0] += da
        y[1] += du
        y[2] += dw
