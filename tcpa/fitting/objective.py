"""The fit-coupling objective (the paper's): the sum over the two states (temperatures) of the mean
squared error of the measured quantity (strain under force control, force under displacement
control). A point whose equilibrium fails counts with a miss of ``max|data| + range(data)`` (a
penalty, reported in the per-point status), never as a silent NaN."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tcpa.effects import assembly
from tcpa.fitting.plan import FALLBACK_CHUNK, PlanUnavailable, plan_for
from tcpa.io.data import TensileData
from tcpa.physics.model import build_model
from tcpa.scene.cases import case_of, case_overrides
from tcpa.solver import Status, equilibrium
from tcpa.solver.labelled import VARIABLES

#: Newton iterations per point in :meth:`Objective.lower_bound`: a point that converges within
#: them takes the same iterates as with more (the same start, the same steps). A warm-started
#: point takes 1-3, the first of a path (from rest) up to about 10.
BOUND_MAX_ITER = 12

DEFAULT_BOUNDS = {
    "geometry.initial_internal_twist": (0.0, 500.0),
    "coupling.B_C1": (-1e-3, 1e-3),
    "coupling.B_C2": (-1e-6, 1e-6),
    "coupling.tau_i2": (-500.0, 500.0),
}


def free_parameters(scene, case: str) -> dict[str, tuple[float, float]]:
    """Dotted names and bounds fitted for ``case``: the case's own plus the scene's ``fit.free``."""
    names = ["geometry.initial_internal_twist"]
    # Under the material-frame reading the internal twist is locked at tau_00, so the
    # first-order coupling term vanishes identically: B_C1 is not a parameter there.
    locked = build_model(scene.with_values(case_overrides(case))).locks_internal_twist
    if case[1] in "12" and not locked:
        names.append("coupling.B_C1")
    if case[1] == "2":
        names += ["coupling.B_C2", "coupling.tau_i2"]
    free = {n: tuple(scene.fit.free.get(n, DEFAULT_BOUNDS[n])) for n in names}
    for n, b in scene.fit.free.items():
        if n not in free and not (n in DEFAULT_BOUNDS and n not in names):
            free[n] = tuple(b)
    if locked:
        free.pop("coupling.B_C1", None)
    return free


#: The fields of an :class:`~tcpa.solver.EquilibriumResult` a re-solve replaces per point: its
#: per-point variables (:data:`tcpa.solver.labelled.VARIABLES`) and the converged flags.
_FIELDS = (*VARIABLES, "converged")
#: Equilibria per parameter set above which a Jacobian's columns are solved one by one
#: (:meth:`Objective.jacobian_map`): measured on the 1,000,000-row benchmark fit, stacking
#: gains nothing there.
STACK_BELOW = 65536


def path_stages(scene, temperature, tol: float | None = None, **load):
    """:func:`path_equilibrium` in stages: yields (result, pending), ``pending`` the flat indices
    of the points whose outcome is not yet known (their entries in the result are not final).

    1. the warm-started paths, without the fallback, each up to its first limit point (past it
       no point is plainly converged: the path marks it a limit point or a fold); the points
       they give plainly converged are final;
    2. every other point solved on its own from rest, with the continuation fallback where
       Newton fails (:func:`~tcpa.solver.api.equilibrium`; a point's outcome does not depend on the
       others in its call), in chunks of doubling size.

    A caller that needs only a bound (a fit ranking its starts) stops early: far from the data
    most points fail from rest too, each after many iterations. (A fit's Jacobian runs both
    stages of its columns together: :func:`first_stages`, :func:`resolved_stages`.)"""
    ((kind, v),) = load.items()
    kw = {} if tol is None else {"tol": tol}
    r = equilibrium(scene, temperature, **_FIRST_STAGE, **kw, **{kind: v})
    again, Tb, vb = _pending(r, temperature, v)
    size = FALLBACK_CHUNK
    while again.size:
        yield r, again
        now, again = again[:size], again[size:]
        _put(r, now, equilibrium(scene, Tb[now], **kw, **{kind: vb[now]}))
        size *= 2
    yield r, again


def _pending(r, temperature, v) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The flat indices of the points stage 1 gave ``r`` as not plainly converged, and the
    temperatures and loads ``v`` of every point, flat (the latter two empty when none is)."""
    again = np.flatnonzero(r.status.ravel() != Status.CONVERGED)
    if not again.size:
        return again, again, again
    return again, np.broadcast_to(temperature, r.status.shape).ravel(), np.broadcast_to(v, r.status.shape).ravel()


def resolved_stages(calls: list[tuple], firsts: list) -> None:
    """Stage 2 of :func:`path_stages` of each ``(model, temperature, load)`` of ``calls``, in place
    on its stage 1 result of ``firsts``, all in one call (:func:`~tcpa.solver.many.equilibria`:
    the points that fail from rest continued together); each result that of its own
    :func:`path_equilibrium`."""
    from tcpa.solver.many import equilibria

    todo, again_of = [], []
    for (model, T, load), r in zip(calls, firsts, strict=True):
        ((kind, v),) = load.items()
        again, Tb, vb = _pending(r, T, v)
        if again.size:
            todo.append((model, Tb[again], {kind: vb[again]}))
            again_of.append((r, again))
    for (r, again), r2 in zip(again_of, equilibria(todo), strict=True):
        _put(r, again, r2)


#: The options of stage 1 of :func:`path_stages`: warm-started paths, each up to its first
#: limit point, no fallback.
_FIRST_STAGE = dict(path_axis=-1, fallback=False, path_stop="limit")


def first_stages(calls: list[tuple]) -> list:
    """Stage 1 of :func:`path_stages` of each ``(model, temperature, load)`` of ``calls`` in one
    call of the kernel (:func:`~tcpa.solver.many.equilibria`; each result that of its own call)."""
    from tcpa.solver.many import equilibria

    return equilibria(calls, **_FIRST_STAGE)


def _put(r, idx: np.ndarray, r2) -> None:
    """Write the flat result ``r2`` into ``r`` at the flat indices ``idx``."""
    at = np.unravel_index(idx, r.status.shape)
    for f in _FIELDS:
        getattr(r, f)[at] = getattr(r2, f)


def path_equilibrium(scene, temperature, tol: float | None = None, **load):
    """Equilibria along increasing loads (``force=`` or ``strain=``, each row of a 2-D array a
    path at the temperature of that row of ``temperature`` (n, 1)), warm-started; every point a
    path does not give as plainly converged (a fold, a limit point, a failure) is solved again
    on its own from rest, with the continuation fallback where Newton fails, so the result is
    that of independent solves wherever those are unique (:func:`path_stages`)."""
    *_, (r, _) = path_stages(scene, temperature, tol, **load)
    return r


class Objective:
    """The fit objective for one case, with its per-state parts and residual vector."""

    def __init__(self, scene, data: TensileData, case: str | None, free: dict | None = None):
        """``case`` selects a formulation (None: the scene's own); ``free`` (dotted name ->
        bounds) replaces the case's free parameters."""
        self.base = scene.with_values(case_overrides(case)) if case else scene
        self.data = data
        self.case = case or case_of(scene)
        self.free = dict(free) if free is not None else free_parameters(scene, case)
        self.names = list(self.free)
        self.lo = np.array([b[0] for b in self.free.values()])
        self.hi = np.array([b[1] for b in self.free.values()])
        self.states = data.states()
        self.rows = [np.flatnonzero(data.temperature == t) for t in self.states]
        # Rows of one temperature at the same load are one equilibrium; the distinct loads of a
        # temperature, in increasing order, are one warm-started path (every row still counts:
        # ``inverse`` maps each row to its equilibrium).
        key = data.force if data.measured == "strain" else data.strain
        self.paths = [np.unique(key[rows], return_inverse=True) for rows in self.rows]
        self.in_order = [
            bool(rows.size and rows[-1] - rows[0] + 1 == rows.size and np.array_equal(inv, np.arange(rows.size)))
            for rows, (_, inv) in zip(self.rows, self.paths, strict=True)
        ]
        # All temperatures in one call, a path each (padded with its last load), so that the
        # paths run in parallel.
        width = max(u.size for u, _ in self.paths)
        self.loads = np.array([np.pad(u, (0, width - u.size), mode="edge") for u, _ in self.paths])
        # Each row's equilibrium as a flat index into the (state, load) paths of every state.
        self.gather = np.empty(data.temperature.size, dtype=np.int64)
        for i, (rows, (_, inv)) in enumerate(zip(self.rows, self.paths, strict=True)):
            self.gather[rows] = i * width + inv
        self.weights = np.empty(data.temperature.size)
        for rows in self.rows:
            self.weights[rows] = 1.0 / math.sqrt(rows.size)
        v = data.values
        self.penalty = float(np.max(np.abs(v)) + np.ptp(v) + 1e-12)
        self.evaluations = 0
        #: Evaluate on the objective's plan (:mod:`tcpa.fitting.plan`) where its structure allows;
        #: False: always on the present path (the plan's test oracle).
        self.use_plan = True
        #: With the plan: its kernel rows from one generated function (:mod:`tcpa.fitting.compiled`)
        #: where the effects' hooks can be traced; False: from the hooks at every evaluation.
        self.use_compiled = True
        self._plan: Any = None  # (finalized at the first evaluation; False: none holds)

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_plan"] = None  # a plan is this process's own (its scene is written in place)
        return state

    @property
    def plan(self):
        """This objective's :class:`~tcpa.fitting.plan.Plan`, finalized at the first use, or None
        where ``use_plan`` is off or the structure is one a plan does not hold."""
        if not self.use_plan:
            return None
        if self._plan is None:
            self._plan = plan_for(self, self.use_compiled) or False
        return self._plan or None

    def _planned(self, ask):
        """``ask(plan)`` on this objective's plan, or None where there is none or it gives
        None; values the plan does not hold end its use (the present path from then on)."""
        plan = self.plan
        if plan is None:
            return None
        try:
            return ask(plan)
        except PlanUnavailable:
            self._plan = False
            return None

    @property
    def path(self) -> str:
        """Which path evaluates this objective: ``"compiled"`` (the plan with its rows generated,
        :mod:`tcpa.fitting.compiled`), ``"plan"`` (:mod:`tcpa.fitting.plan`) or ``"python"`` (a
        scene copy and a model per evaluation)."""
        plan = self.plan
        return "python" if plan is None else ("compiled" if plan.compiled is not None else "plan")

    # Coupling constants span orders of magnitude around zero with either sign: the fast route
    # searches them on an asinh scale (resolution near zero), the rest linearly.
    _ASINH = ("coupling.B_C1", "coupling.B_C2")

    def _scale(self, j):
        return 1e-3 * max(abs(self.lo[j]), abs(self.hi[j]))

    def _maps(self) -> list[tuple]:
        """Per parameter: (name, lo, hi, None) for a linear one, (name, lo, hi, (c, a, b)) for one on
        an asinh scale (c, a, b numpy scalars, as :meth:`params` has always computed with them;
        lo and hi Python floats: the same IEEE operations as on numpy scalars, without their
        cost); kept while the bounds are these."""
        key = (tuple(self.names), self.lo.tobytes(), self.hi.tobytes())
        held = getattr(self, "_maps_of", None)
        if held is None or held[0] != key:
            maps = []
            for j, n in enumerate(self.names):
                lo, hi = self.lo[j], self.hi[j]
                if n in self._ASINH:
                    c = self._scale(j)
                    maps.append((n, float(lo), float(hi), (c, np.arcsinh(lo / c), np.arcsinh(hi / c))))
                else:
                    maps.append((n, float(lo), float(hi), None))
            held = self._maps_of = (key, maps)
        return held[1]

    def params(self, u: np.ndarray) -> dict[str, float]:
        out = {}
        for (n, lo, hi, asinh), uj in zip(self._maps(), np.asarray(u, dtype=float).tolist(), strict=True):
            uj = min(max(uj, 0.0), 1.0)  # (np.clip's: NaN stays NaN)
            if asinh is not None:
                c, a, b = asinh
                out[n] = float(min(max(c * np.sinh(a + uj * (b - a)), lo), hi))
            else:
                out[n] = float(lo + uj * (hi - lo))
        return out

    def params_many(self, us) -> list[dict[str, float]]:
        """:meth:`params` of each of ``us`` (the same values: the linear maps as array
        operations, element by element the same IEEE operations; the asinh ones as there)."""
        U = np.asarray(us, dtype=float)
        if U.ndim != 2 or U.shape[0] < 2:
            return [self.params(u) for u in U.reshape(-1, len(self.names))]
        U = np.minimum(np.maximum(U, 0.0), 1.0)  # (NaN stays NaN)
        cols = []
        for j, (_, lo, hi, asinh) in enumerate(self._maps()):
            if asinh is None:
                cols.append((lo + U[:, j] * (hi - lo)).tolist())
            else:
                c, a, b = asinh
                cols.append([float(min(max(c * np.sinh(a + uj * (b - a)), lo), hi)) for uj in U[:, j].tolist()])
        names = self.names
        return [dict(zip(names, row, strict=True)) for row in zip(*cols, strict=True)]

    def unit(self, params: dict[str, float]) -> np.ndarray:
        """Inverse of :meth:`params` (missing names at zero, clipped to the bounds)."""
        u = np.empty(len(self.names))
        for j, n in enumerate(self.names):
            x = min(max(params.get(n, 0.0), self.lo[j]), self.hi[j])
            if n in self._ASINH:
                c = self._scale(j)
                a, b = np.arcsinh(self.lo[j] / c), np.arcsinh(self.hi[j] / c)
                u[j] = (np.arcsinh(x / c) - a) / (b - a)
            else:
                u[j] = (x - self.lo[j]) / (self.hi[j] - self.lo[j])
        return np.clip(u, 0.0, 1.0)

    def scene_values(self, params: dict[str, float]) -> dict[str, float]:
        """The scene values a parameter vector sets (here the parameters themselves; a subclass
        may map them, e.g. fractions to slopes)."""
        return params

    def predict(self, params: dict[str, float], states=None, exact: bool = True):
        """Predicted measured quantity and status per row (NaN where the point failed).

        ``exact=False``: from the warm-started paths alone, at most ``BOUND_MAX_ITER`` Newton
        iterations a point, no re-solve and no fallback; NaN except on the plainly converged start
        of each path (every point up to its first that is not). Those points have the exact run's
        history (the same starts, the same iterates: its first stage is the same warm-started
        paths, :func:`path_stages`), so their prediction is exact. See :meth:`lower_bound`."""
        return self._predict(params, states, exact)

    def _predict(self, params, states=None, exact: bool = True, status: bool = True):
        """:meth:`predict`; ``status=False``: without the per-row status (None)."""
        self.evaluations += 1
        if states is None:
            got = self._planned(
                lambda p: (
                    p.predict(params, status)
                    if exact
                    else (p.compiled.bound(params, BOUND_MAX_ITER) if p.compiled is not None else None)
                )
            )
            if got is not None:
                return got
        elif exact:  # some states alone (the optuna route's first state, then the rest)
            got = self._planned(
                lambda p: p.compiled.predict_states(params, states, status) if p.compiled is not None else None
            )
            if got is not None:
                return got
        model = self._model(params)
        if model is None:
            return self._no_scene()
        which = list(range(len(self.states)) if states is None else states)
        T, load = self._load(model, which)
        if exact:
            r = path_equilibrium(model, T, **load)
            ok = r.converged
        else:
            r = equilibrium(
                model, T, path_axis=-1, fallback=False, max_iter=BOUND_MAX_ITER, path_stop="failure", **load
            )
            ok = np.logical_and.accumulate(r.status == Status.CONVERGED, axis=1)
        return self._rows(model, which, r, ok, status)

    def _model(self, params):
        """The model of a parameter vector, or None where it makes no admissible scene (say, a
        rigidity <= 0 in the temperature range: :func:`~tcpa.effects.assembly.admissibility`).
        Any error is raised: a bug is never a penalty."""
        scene = self.base.with_fitted(self.scene_values(params), check=False)
        effects, why = assembly.admissibility(scene)  # with_fitted's check, its effects kept
        return None if why is not None else build_model(scene, effects)

    def _no_scene(self):
        n = self.data.temperature.size
        return np.full(n, np.nan), np.full(n, Status.NO_CONVERGENCE, dtype=np.int8)

    def _load(self, model, which):
        """Temperatures (n, 1) [C] and the load keyword of the paths of the states ``which``.
        The test's protocol (e.g. slack in the clamps) maps recorded loads to the muscle's."""
        T = np.array([self.states[i] for i in which])[:, None]
        loads = self.loads if len(which) == len(self.states) else self.loads[which]
        return T, ({"force": loads} if self.data.measured == "strain" else {"strain": model.muscle_strain(loads)})

    def _rows(self, model, which, r, ok, status: bool = True):
        """Per row: the recorded quantity of the equilibria ``r`` of the paths ``which`` where
        ``ok`` (NaN elsewhere), and the status (None if not ``status``)."""
        out = model.recorded_strain(r.strain) if self.data.measured == "strain" else model.recorded_force(r.force)
        pred = self._per_row(np.where(ok, out, np.nan), which, np.nan)
        return pred, self._per_row(r.status, which, Status.NO_CONVERGENCE) if status else None

    def _per_row(self, a, which, fill):
        """Per row, the entry of (paths ``which``, load) array ``a`` of its equilibrium; ``fill``
        on rows of other states."""
        if list(which) == list(range(len(self.states))):  # every state, in order: one gather
            return np.ascontiguousarray(a).reshape(-1)[self.gather]
        out = np.full(self.data.temperature.size, fill, dtype=a.dtype)
        for j, i in enumerate(which):
            if self.in_order[i]:  # the state's rows are one block, its loads distinct and increasing
                out[self.rows[i][0] : self.rows[i][-1] + 1] = a[j][: self.rows[i].size]
            else:
                out[self.rows[i]] = a[j][self.paths[i][1]]
        return out

    def _errors(self, pred, states=None, missing=None) -> list[float]:
        """Mean squared miss per state; a row without a prediction counts ``missing`` (per row,
        default the penalty)."""
        v = self.data.values
        out = []
        for i in range(len(self.states)) if states is None else states:
            rows = self.rows[i]
            m = self.penalty if missing is None else missing[rows]
            miss = np.where(np.isfinite(pred[rows]), pred[rows] - v[rows], m)
            out.append(float(np.mean(miss**2)))
        return out

    def state_errors(self, params, states=None, exact: bool = True) -> list[float]:
        """Mean squared miss per state; ``exact=False``: of :meth:`lower_bound` (a missing point
        counts 0, not the penalty)."""
        pred, _ = self.predict(params, states, exact)
        return self._errors(pred, states, None if exact else np.zeros(pred.size))

    def value(self, params) -> float:
        return float(sum(self.state_errors(params)))

    def bound(self, params) -> tuple[float, bool]:
        """:meth:`lower_bound`, and whether it is the value (every point exact on the paths)."""
        pred, _ = self.predict(params, exact=False)
        exact = bool(np.isfinite(pred).all())
        return float(sum(self._errors(pred, None, None if exact else np.zeros(pred.size)))), exact

    def lower_bound(self, params) -> float:
        """A lower bound of :meth:`value` from the warm-started paths alone: the points that are
        exact there count their miss, every other point 0 (its exact miss or penalty is >= 0).
        It costs one path solve, without the re-solves and the fallback that dominate the value
        of parameters far from the data (tests/test_fit_bound.py)."""
        return self.bound(params)[0]

    def value_above(self, params, cap: float) -> tuple[float, bool]:
        """(:meth:`value`, True), always where it is <= ``cap``; else (a lower bound > ``cap``, False),
        from only the stages of :func:`path_stages` needed to show it: after each stage the
        points known count their miss or the penalty, the pending ones 0. Far from the data most
        points fail, and a few thousand of them certify that, without continuing the rest."""
        self.evaluations += 1
        got = self._planned(lambda p: p.compiled.value_above(params, cap) if p.compiled is not None else None)
        if got is not None:
            return got
        model = self._model(params)
        if model is None:
            return float(sum(self._errors(self._no_scene()[0]))), True
        which = list(range(len(self.states)))
        T, load = self._load(model, which)
        for r, pending in path_stages(model, T, **load):
            known = np.ones(r.status.shape, dtype=bool)
            known.reshape(-1)[pending] = False
            pred, _ = self._rows(model, which, r, r.converged & known)
            missing = np.where(self._per_row(known, which, True), self.penalty, 0.0)
            b = float(sum(self._errors(pred, None, missing)))
            if not pending.size or b > cap:
                return b, not pending.size

    def residuals(self, u: np.ndarray) -> np.ndarray:
        """Residuals whose squared sum is the objective: (pred - data)/sqrt(n_state)."""
        pred, _ = self._predict(self.params(u), status=False)
        return self._residuals(pred)

    def _residuals(self, pred: np.ndarray) -> np.ndarray:
        miss = pred - self.data.values
        miss[~np.isfinite(pred)] = self.penalty
        return miss * self.weights

    def residuals_many(self, us) -> list[np.ndarray]:
        """:meth:`residuals` of each of ``us``, the same arrays, with the warm-started paths of
        every parameter set in one call of the kernel (:func:`first_stages`) and their re-solves in
        one more (:func:`resolved_stages`): a finite-difference Jacobian's columns cost about
        one evaluation's fixed cost, not one each."""
        us = list(us)
        self.evaluations += len(us)
        params = self.params_many(us)
        preds = self._planned(lambda p: p.compiled.predict_many(params) if p.compiled is not None else None)
        if preds is not None:
            return list(self._residuals(np.stack(preds)))  # (row by row, the same operations)
        models = self._planned(lambda p: p.models(params))
        if models is None:
            models = [self._model(p) for p in params]
        which = list(range(len(self.states)))
        loads = {i: self._load(m, which) for i, m in enumerate(models) if m is not None}
        calls = [(models[i], T, ld) for i, (T, ld) in loads.items()]
        stages = first_stages(calls)
        resolved_stages(calls, stages)  # in place: each result now that of its path_equilibrium
        results = dict(zip(loads, stages, strict=True))
        out = []
        for i, m in enumerate(models):
            if m is None:
                out.append(self._residuals(self._no_scene()[0]))
                continue
            r = results[i]
            out.append(self._residuals(self._rows(m, which, r, r.converged, False)[0]))
        return out

    def jacobian_map(self, fun, xs) -> list[np.ndarray]:
        """A map-like ``workers`` for scipy's ``least_squares`` over this objective's
        :meth:`residuals` (``fun``, wrapped by scipy): the finite-difference columns of a
        Jacobian at once (:meth:`residuals_many`), for objectives of at most
        ``STACK_BELOW`` equilibria; larger ones column by column, as scipy would (their kernel
        time outweighs the Python saved, and the stacked arrays cost memory)."""
        if self.loads.size > STACK_BELOW:
            return list(map(fun, xs))
        return [np.atleast_1d(f) for f in self.residuals_many(xs)]


@dataclass
class CaseFit:
    """One formulation fitted by one route: the fitted ``params`` (dotted names), the objective
    and each state's mean squared error, the prediction and status per data row, the wall time
    [s], the objective evaluations (and optuna trials, pruned trials), the parameters at a bound,
    the fit's status and the path that evaluated the objective."""

    case: str
    method: str
    params: dict[str, float]
    objective: float
    state_mse: list[float]
    prediction: np.ndarray
    point_status: np.ndarray
    wall_time_s: float
    evaluations: int
    trials: int = 0
    pruned: int = 0
    at_bound: list[str] = field(default_factory=list)
    status: str = "converged"
    #: Which path evaluated the objective (:attr:`Objective.path`: "plan" or "python").
    path: str = "python"


def _finish(obj: Objective, method, params, t0, trials=0, pruned=0, status="converged") -> CaseFit:
    pred, st = obj.predict(params)
    errs = obj.state_errors(params)
    at_bound = [
        n
        for n, v in params.items()
        if min(abs(v - obj.free[n][0]), abs(v - obj.free[n][1])) < 1e-3 * (obj.free[n][1] - obj.free[n][0])
    ]
    if not np.all((st == Status.CONVERGED) | (st == Status.FOLD)):
        status = f"{int(np.sum((st != Status.CONVERGED) & (st != Status.FOLD)))} data points without equilibrium"
    return CaseFit(
        obj.case,
        method,
        params,
        float(sum(errs)),
        errs,
        pred,
        st,
        time.perf_counter() - t0,
        obj.evaluations,
        trials,
        pruned,
        at_bound,
        status,
        obj.path,
    )
