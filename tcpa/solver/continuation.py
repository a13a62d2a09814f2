"""The fallback of the solver: points that failed from their start are continued from the
unloaded rest state along an adaptive homotopy, and finished at the points themselves.

A point's homotopy depends on nothing but the point (its steps are its own), so the failed
points of several calls of one kernel are continued together (:func:`fall_back_joint`, one
homotopy whose every step is one call of the kernel) with the results each call has alone."""

from __future__ import annotations

import numpy as np

from tcpa.solver.grid import Grid
from tcpa.solver.problem import Batch, JointProblem, Outputs, Problem, solve_flat, stability
from tcpa.solver.status import N_STATUS, Status

__all__ = ["continuation", "fall_back", "fall_back_joint"]


def continuation(p: Problem, b: Batch, tol: float, max_iter: int, max_steps: int = 40, dt_min: float = 5e-3):
    """Adaptive homotopy from the unloaded rest state to each point (the fallback path).

    Returns (y, iterations, converged, fold) where ``fold`` flags a change of the number of
    negative Hessian eigenvalues along the way (a fold or branch point was passed).
    """
    n = b.T.shape[0]
    t = np.zeros(n)
    dt = np.full(n, 0.125)
    T_ref = p.reference_temperature(b)
    b0 = b.toward(t, T_ref)
    y = p.start(b0)
    its = np.zeros(n, dtype=np.int64)
    failed = np.zeros(n, dtype=bool)
    fold = np.zeros(n, dtype=bool)
    _, neg_prev = stability(p, y, b0)
    for _ in range(max_steps):
        act = np.flatnonzero((t < 1.0) & ~failed)
        if act.size == 0:
            break
        tt = np.minimum(t[act] + dt[act], 1.0)
        every = act.size == n
        T_act = T_ref[act] if isinstance(T_ref, np.ndarray) and T_ref.ndim and not every else T_ref
        bt = (b if every else b.take(act)).toward(tt, T_act)
        o = solve_flat(p, bt, y if act.size == n else y[:, act], tol, min(max_iter, 15))
        its[act] += o.iterations
        c = o.residual < tol  # Newton met the tolerance (the helix is judged at the end)
        if c.any():
            ok = act[c]
            y[:, ok], t[ok] = o.Y[:, c], tt[c]
            dt[ok] = np.minimum(dt[ok] * 1.5, 0.5)
            fold[ok] |= o.neg[c] != neg_prev[ok]
            neg_prev[ok] = o.neg[c]
        bad = act[~c]
        dt[bad] *= 0.25
        failed[bad[dt[bad] < dt_min]] = True
    conv = (t >= 1.0) & ~failed
    return y, its, conv, fold


def fall_back(p: Problem, g: Grid, o: Outputs, pre, warm: bool, tol: float, max_iter: int, ga: float) -> None:
    """Continue the points that failed (not converged, not past a limit point, not decided
    before the solve) from the unloaded rest state, in place on ``o``; on paths, mark the folds
    the new solutions reveal."""
    fall_back_joint([(p, g, o, pre)], warm, tol, max_iter, ga)


def _retry(o: Outputs, pre) -> np.ndarray:
    """The points of ``o`` the fallback continues: failed, and not decided before the solve."""
    c = o.status_counts()
    if c[Status.NO_CONVERGENCE] + c[Status.INADMISSIBLE] + c[Status.STRAIGHTENED] == 0:
        return np.empty(0, dtype=np.int64)
    st = o.status
    retry = np.flatnonzero((st == Status.NO_CONVERGENCE) | (st == Status.INADMISSIBLE) | (st == Status.STRAIGHTENED))
    if pre is not None and retry.size:
        retry = retry[pre[retry] < 0]
    return retry


def fall_back_joint(calls: list[tuple], warm: bool, tol: float, max_iter: int, ga: float) -> None:
    """:func:`fall_back` of each ``(problem, grid, outputs, pre)`` of ``calls``, in place: the
    failed points of calls of one kernel and boundary condition continued together (a
    :class:`~tcpa.solver.problem.JointProblem`), each point as it is alone."""
    runs: dict[tuple, list] = {}
    for p, g, o, pre in calls:
        retry = _retry(o, pre)
        if retry.size:
            runs.setdefault((id(p.kernel), p.flags, p.free, tuple(p.model.rest)), []).append((p, g, o, retry))
    for run in runs.values():
        if len(run) == 1:
            p, g, _, retry = run[0]
            jp, b = p, g.batch(retry)
        else:
            jp, b = JointProblem([r[0] for r in run]), Batch.joined([g.batch(retry) for _, g, _, retry in run])
        y, its, conv, fold = continuation(jp, b, tol, max_iter)
        idx = np.flatnonzero(conv)
        # Finish at the points themselves (the homotopy ends at t = 1 up to rounding).
        f = solve_flat(jp, b.take(idx), y[:, idx], tol, max_iter, gauge_alpha=ga) if idx.size else None
        lo = 0
        for _, g, o, retry in run:
            hi = lo + retry.size
            o.iterations[retry] += its[lo:hi]
            a, z = np.searchsorted(idx, [lo, hi])
            if f is not None and z > a:
                _settle(g, o, retry, idx[a:z] - lo, f, np.arange(a, z), fold[lo:hi], warm)
            lo = hi


def _settle(g: Grid, o: Outputs, retry, idx, f: Outputs, rows, fold, warm: bool) -> None:
    """Put the finished points ``idx`` of ``retry`` (their rows ``rows`` of ``f``) that converged
    into ``o``, those whose homotopy passed a fold marked so; on paths, mark the folds the new
    solutions reveal between neighbours."""
    good = f.status[rows] == Status.CONVERGED
    if not good.any():
        return
    ii, sel = retry[idx[good]], rows[good]
    o.put(ii, f, sel)
    old = np.bincount(o.status[ii], minlength=N_STATUS)
    o.status[ii[fold[idx[good]]]] = Status.FOLD
    o.recount(old, ii)
    o.iterations[ii] += f.iterations[sel]
    if warm:  # a change in the number of negative eigenvalues between neighbours: a fold
        paths = np.unique(ii // g.S)
        st2 = o.status.reshape(g.G, g.S)[paths]
        neg2 = o.neg.reshape(g.G, g.S)[paths]
        okc = (st2 == Status.CONVERGED) | (st2 == Status.FOLD)
        changed = np.zeros_like(okc)
        changed[:, 1:] = okc[:, 1:] & okc[:, :-1] & (neg2[:, 1:] != neg2[:, :-1])
        st2[changed] = Status.FOLD
        flat = (paths[:, None] * g.S + np.arange(g.S)[None, :]).ravel()
        old = np.bincount(o.status[flat], minlength=N_STATUS)
        o.status.reshape(g.G, g.S)[paths] = st2
        o.recount(old, flat)
