"""The kernel's driver: damped Newton per point, over a range of points or of load paths, with
each point's status, stability and reactions computed where its solve ends.

Every kernel module generated from the effects (:mod:`tcpa.solver.kernel.build`) holds this
text after its generated derivatives ``_derivs``, so the driver is compiled with the effects'
derivatives inlined. Imported on its own, this module solves the hand-derived isotropic rod of
:mod:`tcpa.solver.kernel.standin`: that is how its tests run it.

The Newton iteration runs in scaled coordinates ``y = (alpha, l/l_0, lambda l_0)``, ``lambda``
the linking rate; convergence is judged on the balance equations in physical units
(:func:`tcpa.solver.kernel.numerics.point.norms`). The entry point :func:`run_range` is serial:
:class:`tcpa.solver.kernel.build.Kernel` runs it on chunks of points over threads, which spares
the parallel compiler passes a ``prange`` loop costs. The per-point functions are inlined by
LLVM (``forceinline``) rather than in numba's IR (``inline="always"``), which keeps the first
compile short. The arrays inside :func:`run_range` are views without a reference count
(:mod:`tcpa.solver.kernel.numerics.views`). The iterate, the step and the derivatives are
scalars and tuples (registers), not arrays.
"""

import math

import numpy as np
from numba import njit

from tcpa.solver.kernel.numerics.classify import classify, path_status
from tcpa.solver.kernel.numerics.constants import (
    A0,
    ARMIJO,
    EDGE,
    HALF_PI,
    L0,
    LINK0,
    LS,
    MAX_BACKTRACK,
    MAX_DALPHA,
    MAX_DL,
    MAX_DLINK,
    MAX_STALL,
    NW,
    PRED_BLOCK,
    S_CONVERGED,
    S_LIMIT_POINT,
    S_NO_CONVERGENCE,
)
from tcpa.solver.kernel.numerics.eigen import inspect_w
from tcpa.solver.kernel.numerics.jit import INNER, OPTS
from tcpa.solver.kernel.numerics.linalg import free_set, newton_step
from tcpa.solver.kernel.numerics.point import derived, fix, gauge, load, norms, params, store, store_decided
from tcpa.solver.kernel.numerics.predictor import block_weights, carry, start
from tcpa.solver.kernel.numerics.views import keep, unowned, unowned_all
from tcpa.solver.kernel.standin import derivs as _derivs  # replaced in a kernel

_NO_W = (np.nan,) * NW  # (a tuple of the derivatives' type before the first evaluation)


@njit(forceinline=True, **INNER)
def solve_point(y, p, force_control, clamped, mask, tol, max_iter, free, nf, A, g, d, full, M):
    """Damped Newton for one point, in place on y; returns (residual, iterations, finite, the
    derivatives at y).

    One loop with one evaluation site (the start, then every trial step of the backtracking
    line search), so the inlined derivatives are compiled once per solver."""
    fix(y, p, force_control, clamped, mask)
    y0, y1, y2 = y[0], y[1], y[2]
    t0, t1, t2 = y0, y1, y2
    da = du = dw = 0.0
    ok = True
    trial = False  # evaluating a trial step (else the start)
    r = np.inf
    r0 = np.inf
    k = 0
    stall = 0
    t = 1.0
    ls = 0
    w = _NO_W
    while True:
        w2 = _derivs(t0, t1, t2, p, force_control, clamped, mask)
        rt, rt2 = norms(w2, p, free, nf, mask)
        if trial:
            # Backtracking on the residual norm (saddles are equilibria too: no energy descent),
            # at most MAX_BACKTRACK + 1 trials.
            if not (rt2 <= (1.0 - ARMIJO * t) * r0) and ls < MAX_BACKTRACK:
                t *= 0.5
                ls += 1
                t0, t1, t2 = y0 + t * da, y1 + t * du, y2 + t * dw
                continue
            # No decrease MAX_STALL times running: the point has stalled (no solution near).
            stall = 0 if rt2 < r0 else stall + 1
            k += 1
        y0, y1, y2 = t0, t1, t2
        w = w2
        r, r0 = rt, rt2
        if not math.isfinite(r):
            ok = False
            break
        if not (r >= tol and k < max_iter and stall < MAX_STALL and nf > 0):
            break
        da, du, dw = newton_step(w, free, nf, A, g, d, full, M)
        # Keep the step in the domain: |d alpha| <= MAX_DALPHA, l > 0, |alpha| < pi/2.
        s = 1.0
        if abs(da) > MAX_DALPHA:
            s = min(s, MAX_DALPHA / abs(da))
        if du < -MAX_DL * y1:
            s = min(s, -MAX_DL * y1 / du)
        lim = MAX_DLINK * (abs(y2) + 0.1)
        if abs(dw) > lim:
            s = min(s, lim / abs(dw))
        room = (HALF_PI - y0) if da > 0 else (y0 + HALF_PI)
        if abs(da) * s > EDGE * room:
            s = EDGE * room / abs(da)
        if not math.isfinite(s):
            ok = False
            break
        t = s
        ls = 0
        trial = True
        t0, t1, t2 = y0 + t * da, y1 + t * du, y2 + t * dw
    y[0], y[1], y[2] = y0, y1, y2
    return (r if ok else np.inf), k, ok, w


# The outputs of run_range: ``outs`` = (Y, ALPHA, L, TI, TQ, FO, SN, RES, ITS, ST, EIG, NEG, STABLE),
# per point: Y (3, n) the final iterate (written only when ``given``: it is then the start too);
# the helix ALPHA [rad], L [m], TI [rad/m], end torque TQ [N m], axial force FO [N], strain SN
# (force control; NaN otherwise), residual RES (also where the status is not converged), ITS
# iterations, status ST, smallest scaled Hessian eigenvalue EIG and negative count NEG in the free
# directions, STABLE. Points that did not converge hold NaN. ``counts`` (number of status codes,):
# the points of each status are added to it.
@njit(**OPTS)
def run_range(lo, hi, n_steps, warm, given, params_, pre, ga, force_control, clamped, mask, tol, max_iter, stop,
              outs, counts):  # fmt: skip
    """Equilibria of points lo .. hi - 1 of n points in groups of ``n_steps`` (point i is step
    ``i % n_steps`` of group ``i // n_steps``), serially.

    ``params_`` = (PC, PG, GR, PS, SR, PV, VI): the parameters of point i are the constant rows PC,
    then rows GR from PG[:, group], rows SR from PS[:, step], rows VI from PV[:, i]. ``warm``: the
    groups are paths, each point started from its predecessors' solutions when they converged
    (:mod:`tcpa.solver.kernel.numerics.predictor`), and limit points and folds along the path are
    marked; else (and at a path's first point) each point starts from Y[:, i] if ``given``, from
    the as-made rest helix otherwise. ``pre`` (n,) int8, or empty: a status >= 0 decided before
    the solve (the point is skipped). ``ga``: the gauge helix angle of the strain output (NaN: the
    as-made alpha_0). ``max_iter = 0`` inspects the start without iterating. ``stop`` (on paths):
    0 solves every point; 1 leaves the points past a path's first limit point unsolved
    (LIMIT_POINT, for a caller that solves them again on their own); 2 those past its first point
    not plainly converged (NO_CONVERGENCE, for a bound from the plainly converged start of each
    path). ``outs`` and ``counts``: see the comment above."""
    PC, PG, GR, PS, SR, PV, VI = unowned_all(params_)
    Y, ALPHA, L, TI, TQ, FO, SN, RES, ITS, ST, EIG, NEG, STABLE = unowned_all(outs)
    pre, counts = unowned(pre), unowned(counts)
    free_, nf = free_set(force_control, clamped, mask)
    y_, y1_, y2_, WT_ = np.empty(3), np.empty(3), np.zeros(3), np.empty((3, PRED_BLOCK))
    A_, g_, d_, full_, M_ = np.empty((3, 3)), np.empty(3), np.zeros(3), np.zeros(3), np.empty((3, 4))
    p_ = params(PC)  # one point's parameters: constant rows once, group rows per group, ...
    free, y, y1, A, g, d = unowned(free_), unowned(y_), unowned(y1_), unowned(A_), unowned(g_), unowned(d_)
    full, M, p, y2, WT = unowned(full_), unowned(M_), unowned(p_), unowned(y2_), unowned(WT_)
    has_pre = pre.shape[0] > 0
    q_cur, b_lo, b_hi = -1, lo, lo  # the group, the block of points whose predictor weights are in WT
    # The path's state, scalars, started from values that are not literals (lo < 0, lo * 0): a literal
    # would have numba compile the calls that take them twice, for it and for the loop's type.
    prev_conv = prev_ok = seen = prev_okc = skip = lo < 0
    prev_neg = run = lo * 0
    g_last, isg, eigs = np.nan, np.nan, (np.nan, np.nan, np.nan)  # eigs: the last three points'
    for i in range(lo, hi):
        q = i // n_steps
        j = i - q * n_steps
        if q != q_cur:
            q_cur = q
            for k in range(GR.shape[0]):
                p[GR[k]] = PG[k, q]
            prev_conv = prev_ok = seen = prev_okc = skip = False
            run = 0
        for k in range(SR.shape[0]):
            p[SR[k]] = PS[k, j]
        for k in range(VI.shape[0]):
            p[VI[k]] = PV[k, i]
        derived(p)
        if skip or (has_pre and pre[i] >= 0):  # past the path's stop, or decided before the solve
            st = (S_LIMIT_POINT if stop == 1 else S_NO_CONVERGENCE) if skip else pre[i]
            store_decided(i, st, ALPHA, L, TI, TQ, FO, SN, RES, ITS, ST, EIG, NEG, STABLE)
            counts[st] += 1
            prev_conv = prev_ok = prev_okc = False
            run = 0
            continue
        from_prev = warm and prev_conv
        lam, qw, imu, b_lo, b_hi = block_weights(i, hi, b_lo, b_hi, n_steps, PS, SR, PV, VI, WT) if warm else (
            1.0, 0.0, 0.0, b_lo, b_hi)  # fmt: skip
        start(y, y1, y2, p, from_prev, run, given, Y, i, lam, qw, imu)
        moved = from_prev and run >= 2 and (y[0] != y1[0] or y[1] != y1[1] or y[2] != y1[2])  # by the predictor
        r, k, ok, w = solve_point(y, p, force_control, clamped, mask, tol, max_iter, free, nf, A, g, d, full, M)
        conv = ok and r < tol
        st = classify(conv, w[9], w[10], w[11], y[1])
        eig, neg = inspect_w(w, free, nf, A, g, from_prev, run, eigs, lam, qw, imu)
        eigs = (eig, eigs[0], eigs[1])
        if warm:
            st, prev_conv, run, prev_ok, seen, prev_okc, prev_neg = path_status(
                st, conv, neg, prev_conv, run, prev_ok, seen, prev_okc, prev_neg)  # fmt: skip
            skip = (stop == 1 and seen) or (stop == 2 and st != S_CONVERGED)
        if given:
            Y[0, i], Y[1, i], Y[2, i] = y[0], y[1], y[2]
        if force_control:
            g_last, isg = gauge(p, ga, g_last, isg)
        store(i, st, r, k, neg, eig, w, p, force_control, clamped, isg, ALPHA, L, TI, TQ, FO, SN, RES, ITS, ST, EIG,
              NEG, STABLE)  # fmt: skip
        counts[st] += 1
        if moved and conv and k == 0:
            carry(y, w, free, nf, A, g, d, full, M)
    keep(free_, y_, y1_, y2_, A_, g_, d_, full_, M_, p_, WT_)


@njit(**OPTS)
def floor_range(lo, hi, n_steps, params_, force_control, clamped, mask, outs):
    """The per-point floor of :func:`run_range` (``tcpa benchmark``), on points lo .. hi - 1:
    the parameters of each point loaded as :func:`run_range` loads them, its start (the as-made
    rest helix), one evaluation of the derivatives and the balance norm, one Newton step (the 3x3
    solve), and the 12 per-point outputs written; no iteration, line search, classification or
    stability analysis."""
    PC, PG, GR, PS, SR, PV, VI = unowned_all(params_)
    ALPHA, L, TI, TQ, FO, SN, RES, ITS, ST, EIG, NEG, STABLE = unowned_all(outs)
    free_, nf = free_set(force_control, clamped, mask)
    y_ = np.empty(3)
    A_, g_, d_, full_, M_ = np.empty((3, 3)), np.empty(3), np.zeros(3), np.zeros(3), np.empty((3, 4))
    p_ = params(PC)
    free, y, A, g, d = unowned(free_), unowned(y_), unowned(A_), unowned(g_), unowned(d_)
    full, M, p = unowned(full_), unowned(M_), unowned(p_)
    q_cur = -1
    for i in range(lo, hi):
        q = i // n_steps
        j = i - q * n_steps
        if q != q_cur:
            q_cur = q
            for k in range(GR.shape[0]):
                p[GR[k]] = PG[k, q]
        for k in range(SR.shape[0]):
            p[SR[k]] = PS[k, j]
        for k in range(VI.shape[0]):
            p[VI[k]] = PV[k, i]
        derived(p)
        y[0], y[1], y[2] = p[A0], p[L0] / p[LS], p[LINK0] * p[LS]  # the as-made rest (as start)
        fix(y, p, force_control, clamped, mask)
        w = _derivs(y[0], y[1], y[2], p, force_control, clamped, mask)
        r, r2 = norms(w, p, free, nf, mask)
        da, du, dw = newton_step(w, free, nf, A, g, d, full, M)
        ALPHA[i], L[i], TI[i] = y[0] + da, y[1] + du, y[2] + dw
        TQ[i], FO[i], SN[i] = w[13], w[12], w[15]  # written for the memory traffic, not reactions
        RES[i] = r
        ITS[i] = 1
        ST[i] = S_CONVERGED if r < 1.0 else S_NO_CONVERGENCE
        EIG[i] = r2
        NEG[i] = 0
        STABLE[i] = r2 > 0.0
    keep(free_, y_, A_, g_, d_, full_, M_, p_)


@njit(**OPTS)
def derivatives(Y, PC, PV, VI, force_control, clamped, mask):
    """The NW per-point quantities of ``_derivs`` for every column of Y (for tests and tools)."""
    n = Y.shape[1]
    W = np.empty((NW, n))
    p = params(PC)
    for i in range(n):
        load(p, PV, VI, i)
        derived(p)
        w = _derivs(Y[0, i], Y[1, i], Y[2, i], p, force_control, clamped, mask)
        for k in range(NW):
            W[k, i] = w[k]
    return W
