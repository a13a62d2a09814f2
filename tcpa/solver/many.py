"""Equilibria of several models in one call of the kernel: :func:`~tcpa.solver.many.equilibria`.

A fit's finite-difference Jacobian asks for the same loads under a few parameter sets, each a
model of its own. Solved one by one, each call pays the solver's fixed cost in Python (the
grid, the kernel's rows, the statuses, the result) for a kernel run of microseconds. Here the
models' grids are stacked along the group axis (a model's constants become rows that vary by
group) and the kernel runs once; every point reads the values it would read alone and is solved
independently of the others, so each model's result is that of
:func:`~tcpa.solver.api.equilibrium` bit for bit (tests/test_many.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from tcpa.solver.api import _path_stop, _setup, _to_result
from tcpa.solver.continuation import fall_back_joint
from tcpa.solver.grid import Grid
from tcpa.solver.params import GridParams
from tcpa.solver.params import pack_grid as _pack_rows
from tcpa.solver.problem import Outputs, Problem, run_kernel
from tcpa.solver.result import DEFAULT_TOL, EquilibriumResult
from tcpa.solver.status import N_STATUS

__all__ = ["equilibria"]


def equilibria(
    calls: Sequence[tuple[object, object, dict]],
    *,
    tol: float = DEFAULT_TOL,
    max_iter: int = 50,
    path_axis: int | None = None,
    fallback: bool = True,
    path_stop: str | None = None,
) -> list[EquilibriumResult]:
    """:func:`~tcpa.solver.api.equilibrium` of each ``(scene or model, temperature, loads)`` of
    ``calls`` (``loads``: its keywords ``force=``/``strain=``, ``torque=``, ``end_rotation=``),
    with the options shared; the results in order, each equal to its own call's.

    Calls whose inputs broadcast to one shape and whose models share a kernel, its effects and
    the boundary conditions run in one call of the kernel; any other call runs on its own
    (each call is set up once). The points that fail from their start in any of the calls are
    continued together (:func:`~tcpa.solver.continuation.fall_back_joint`)."""
    stop = _path_stop(path_stop, path_axis)
    out: list[EquilibriumResult | None] = [None] * len(calls)
    setups = []
    for i, (scene, temperature, loads) in enumerate(calls):
        s = _setup(
            scene,
            temperature,
            loads.get("force"),
            loads.get("strain"),
            loads.get("torque"),
            loads.get("end_rotation"),
            None,
            None,
            path_axis,
            tol,
        )
        if isinstance(s, EquilibriumResult):
            out[i] = s
        else:
            setups.append((i, s))
    parts: list[tuple[int, tuple]] = []
    for members in _together(setups):  # a call that shares with none is solved alone the same way
        solved = _solve_together([s for _, s in members], tol, max_iter, stop)
        parts += [(i, part) for (i, _), part in zip(members, solved, strict=True)]
    if fallback:
        warm = path_axis is not None
        fall_back_joint([(p, g, o, pre) for _, (p, g, o, pre, _, _) in parts], warm, tol, max_iter, math.nan)
    for i, (p, g, o, _, dims, coords) in parts:
        r = _to_result(p, g, o, tol)
        r.dims, r.coords = dims, coords
        out[i] = r
    return out  # type: ignore[return-value]


def _together(setups: list) -> list[list]:
    """The setups in runs that can share a kernel call (one kernel, flags, grid shape, warm)."""
    runs: dict[tuple, list] = {}
    for i, s in setups:
        p, g, _, _, _, warm = s
        key = (id(p.kernel), p.flags, p.free, g.G, g.S, g.shape, g.axis, warm)
        runs.setdefault(key, []).append((i, s))
    return list(runs.values())


def _solve_together(setups: list, tol: float, max_iter: int, stop: int) -> list[tuple]:
    """One kernel call on the stacked grids of ``setups``; each model's (problem, grid, outputs,
    statuses decided before the solve, dims, coords), before any fallback."""
    ps: list[Problem] = [s[0] for s in setups]
    gs: list[Grid] = [s[1] for s in setups]
    G, S, warm = gs[0].G, gs[0].S, setups[0][5]
    P = _stacked_rows(ps, gs)
    pres = [s[2] for s in setups]
    pre = (
        None
        if all(x is None for x in pres)
        else np.concatenate([np.full(g.n, -1, np.int8) if x is None else x for x, g in zip(pres, gs, strict=True)])
    )
    o = run_kernel(ps[0], P, len(gs) * G * S, S, warm, tol, max_iter, pre=pre, stop=stop)
    return [
        (p, g, _part(o, m * g.n, (m + 1) * g.n), pre_m, dims, coords)
        for m, (p, g, pre_m, dims, coords, _) in enumerate(setups)
    ]


def _stacked_rows(ps: list[Problem], gs: list[Grid]) -> GridParams:
    """The kernel's rows of every model's grid, stacked along the groups: a row one value in
    every model stays one value; otherwise each model's value is held per group (and per step
    where it varies by step)."""
    names = ps[0].kernel.layout.names
    vals = [
        p.row_values(g.T, g.rest, g.force, g.torque, g.link, g.alpha_fix, g.Ls, g.Es)
        for p, g in zip(ps, gs, strict=True)
    ]
    G, S = gs[0].G, gs[0].S
    merged = {}
    for k in names:
        # A value of one entry (a 0-d or (1, 1) array) packs as its float (one value: a constant
        # row): read as one, it takes the branch of floats.
        vs = [x.item() if type(x) is np.ndarray and x.size == 1 else x for x in (v[k] for v in vals)]
        if all(isinstance(x, float) for x in vs):  # one value per model (most rows)
            same = all(x == vs[0] for x in vs) or all(math.isnan(x) for x in vs)
            merged[k] = vs[0] if same else np.repeat(np.array(vs), G)[:, None]
            continue
        arrs = [np.asarray(x, dtype=float) for x in vs]
        arrs = [a.reshape((1,) * (2 - a.ndim) + a.shape) if a.ndim < 2 else a for a in arrs]
        if all(a.size == 1 for a in arrs):
            first = arrs[0].flat[0]
            if all(a.flat[0] == first for a in arrs) or all(math.isnan(a.flat[0]) for a in arrs):
                merged[k] = arrs[0]
                continue
        if all(a.shape[0] == 1 for a in arrs) and all(a is arrs[0] or np.array_equal(a, arrs[0]) for a in arrs):
            merged[k] = arrs[0]  # one step row shared by every model (a load ramp): kept once
            continue
        width = S if any(a.shape[1] > 1 for a in arrs) else 1
        merged[k] = np.concatenate([a if a.shape == (G, width) else np.broadcast_to(a, (G, width)) for a in arrs])
    return _pack_rows(names, merged, len(gs) * G, S)


def _part(o: Outputs, lo: int, hi: int) -> Outputs:
    """The points ``lo`` to ``hi`` of ``o`` as outputs of their own, with their counts (views:
    the models' parts are disjoint, and copying a large call's outputs costs more than its
    Python)."""
    part = Outputs(
        Y=o.Y[:, lo:hi] if o.Y.shape[1] else o.Y,
        **{f: getattr(o, f)[lo:hi] for f in ("iterations", *Outputs.POINT_FIELDS)},
    )
    part.counts = np.zeros((1, N_STATUS), dtype=np.int64)
    part.counts[0] = np.bincount(part.status, minlength=N_STATUS)
    return part
