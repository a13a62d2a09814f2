"""A fit's plan compiled: the kernel's rows as one generated function of the free values.

:class:`Compiled` is made from a :class:`~tcpa.fitting.plan.Plan` once per objective. It
evaluates the effects' hooks (reference rigidities, temperature laws, section factors, rest
constants, rest constants at temperature, the energy scale) once on a scene whose free values
are traced (:mod:`tcpa.effects.trace`), at the data's temperatures and at the ends of the
scene's range, and writes what they computed as one Python function of the free values: the
kernel's rows that depend on them (one value, or one per temperature), the rigidities the rules
check over the range and at the data's temperatures, and the linking rate. Every other row is a
number found once. An evaluation then is

1. the free values (:meth:`~tcpa.fitting.objective.Objective.params`,
   :meth:`~tcpa.fitting.objective.Objective.scene_values`) written into the plan's scene (what
   the protocol effects read) and passed to the generated function;
2. the rules checked on its numbers (:func:`~tcpa.effects.assembly.nonpositive`): a broken one
   is every row's penalty; a value the statuses before a solve would flag (a rigidity not
   positive at a data temperature, a non-finite linking rate, an inadmissible strain) sends the
   evaluation to the plan, which computes those statuses;
3. the rows placed into the kernel's parameter arrays and one kernel call on the warm-started
   paths; the points they leave take the plan's present-path stage 2.

The generated function replays the hooks' own operations in their order, so its rows are the
hooks' bit for bit, and the compiled plan's residuals equal the plan's and the present path's
(tests/test_plan.py). A hook that branches on a free value cannot be traced: that objective
evaluates on the plan (:attr:`~tcpa.fitting.objective.Objective.path` says which ran).
"""

from __future__ import annotations

import math

import numpy as np

from tcpa.effects import assembly
from tcpa.effects.base import Effect
from tcpa.effects.trace import NotTraceable, Tape, is_traced
from tcpa.physics.model import Model, muscle_strain, recorded_force, recorded_strain
from tcpa.solver import Status
from tcpa.solver.grid import alpha_of_sine, clean_inputs, gauge_sine, prepare_grid
from tcpa.solver.params import GridParams, _stack
from tcpa.solver.problem import Problem, run_kernel
from tcpa.solver.result import DEFAULT_TOL

__all__ = ["Compiled", "PlanUnavailable", "compile_plan"]


class PlanUnavailable(Exception):
    """The objective's structure, or the values it sets, are ones a plan does not hold (the
    reason is the message)."""


def _traced(v) -> bool:
    return is_traced(v) or (isinstance(v, np.ndarray) and v.dtype == object)


class Compiled:
    """A plan's evaluation with its rows generated (see the module docstring).

    Parameters
    ----------
    plan : Plan
        The objective's plan (its scene, effects, grid and fixed statuses).

    Raises
    ------
    TypeError
        A hook the trace cannot follow (it branches on a free value, or asks it for a number),
        or a row of a shape the compiled packing does not hold.
    """

    def __init__(self, plan):
        self.plan = plan
        tape = Tape()
        sc = plan.scene.model_copy(deep=True)
        for (table, name), key in zip(plan.keys.values(), plan.keys, strict=True):
            getattr(sc, table).__dict__[name] = tape.input(key)
        effects = plan.effects
        model = Model(scene=sc, effects=effects)
        self.specs = assembly.rigidity_specs(effects)
        self.positive = [n for n, s in self.specs.items() if s.positive]
        self.specs_positive = {n: self.specs[n] for n in self.positive}
        # The effects with rules of their own (none of the built-in ones): asked on the numbers.
        self.validators = [e for e in effects if type(e).validate is not Effect.validate]
        self.T_range = assembly.range_temperatures(sc, effects)
        fc = plan.force_control
        # Under displacement control the imposed angle is each evaluation's (a placeholder here).
        force, strain = (plan.loads, None) if fc else (None, np.zeros(plan.shape))
        g = prepare_grid(model, plan.T, force, strain, None, None, None, None, plan.shape, 1)
        p = self.problem = Problem(model)
        try:  # whether the energy couples the internal twist, where no fitted value decides it
            coupled = model.twist_coupled()
        except NotTraceable:  # (a coupling constant fitted: clean without the coupling is clean with it)
            coupled = False
        if not clean_inputs(model, p, g, coupled=coupled):
            raise TypeError("the fixed inputs leave points a status before the solve")
        if not fc and _traced(g.rest.alpha_0):
            raise TypeError("the gauge helix angle follows a free value")
        self.gauge_alpha = None if fc else np.asarray(g.rest.alpha_0, dtype=float)
        self.G, self.S = g.G, g.S
        outputs = self._place(p, p.row_values(g.T, g.rest, g.force, g.torque, g.link, g.alpha_fix, g.Ls, g.Es))
        # The checks' values: the rigidities that must be positive over the range and at the
        # data's temperatures, and the linking rate (finite).
        self.n_rows = len(outputs)
        rig_range, rig_T = assembly.rigidities_at(sc, effects, self.T_range), model.rigidities(g.T)
        for n in self.positive:
            outputs += list(np.broadcast_to(rig_range[n], self.T_range.shape))
        self.n_range = len(outputs)
        for n in self.positive:
            outputs += list(np.broadcast_to(rig_T[n], (g.G, 1))[:, 0])
        self.n_at_T = len(outputs)
        outputs += list(np.ravel(g.link))
        self.function, self.source = tape.function(outputs)
        self.n_const = len(self.const_at)
        gi = np.array(self.group_at, dtype=np.int64).reshape(-1, 2)
        self._gr, self._gk = gi[:, 0], gi[:, 1]
        self.recorded_fixed = _recorded_fixed(plan, sc)
        self.evaluations = 0

    def _place(self, p: Problem, values: dict) -> list:
        """Place the kernel's rows ``values``: numbers once into the parameter arrays (one value,
        per group, per step, per point), traced ones as outputs of the generated function (one
        value, or one per group); the outputs, in order (the const rows', then the groups')."""
        fc, G, S = self.plan.force_control, self.G, self.S
        names = p.kernel.layout.names
        const = np.full(len(names), np.nan)
        outputs: list = []
        self.const_at: list[int] = []  # const rows the function gives
        group_rows: list[tuple[int, np.ndarray]] = []  # (row, (G,) values: numbers or traced)
        step_rows: list[tuple[int, np.ndarray]] = []
        var_rows: list[tuple[int, np.ndarray]] = []
        self.afix_row = None
        for j in (j for j, (_, c, e) in enumerate(p._row_plan()) if c >= 0 or e is not None):
            v = values[names[j]]
            if not fc and names[j] == "AFIX":
                self.afix_row = j
                continue
            a = v if isinstance(v, np.ndarray) else np.asarray(v, dtype=object if is_traced(v) else float)
            if a.size == 1:
                x = a.reshape(-1)[0]
                if is_traced(x):
                    self.const_at.append(j)
                    outputs.append(x)
                else:
                    const[j] = float(x)
                continue
            a = a.reshape((1,) * (2 - a.ndim) + a.shape) if a.ndim < 2 else a
            if a.dtype != object:
                const[j] = a.flat[0]
            if a.shape[1] == 1:
                group_rows.append((j, np.broadcast_to(a, (G, 1))[:, 0]))
            elif a.dtype == object:
                raise TypeError(f"row {names[j]}: a free value's row of shape {a.shape}")
            elif a.shape[0] == 1:
                step_rows.append((j, np.asarray(a[0], dtype=float)))
            else:
                var_rows.append((j, np.broadcast_to(a, (G, S)).ravel().astype(float)))
        self.const = const
        self.group_rows = np.array([j for j, _ in group_rows], dtype=np.int64)
        self.group = np.empty((len(group_rows), G))
        self.group_at: list[tuple[int, int]] = []  # (row, group) entries the function gives
        for r, (_, vals) in enumerate(group_rows):
            for k, x in enumerate(vals):
                if is_traced(x):
                    self.group_at.append((r, k))
                    outputs.append(x)
                else:
                    self.group[r, k] = float(x)
        self.step, self.step_rows = _stack(step_rows, S)
        self.var_fixed = var_rows
        return outputs

    def _rows(self, params: dict[str, float], angle: bool = True):
        """The generated rows of ``params``: ("ok", (const rows' values, group rows' values (ng,
        G), loads, the imposed angle's var row or None, the scene values)); ("penalty", None) where a
        rule is broken; ("plan", None) where the statuses before a solve would flag a point (the
        plan computes those). The values are written into the plan's scene first. ``angle=False``:
        without the imposed angle and its check (:meth:`_angles` of many sets at once)."""
        plan = self.plan
        values = plan.values(params)
        plan.write(values)
        if any(e.validate(plan.scene) for e in self.validators):
            return "penalty", None
        out = self.function(*[values[k] for k in plan.keys])
        if not all(v > 0 for v in out[self.n_rows : self.n_range]):  # (NaN: not > 0) the rule, in full
            n_T = len(self.T_range)
            at = self.n_rows
            rng = {n: np.array(out[at + i * n_T : at + (i + 1) * n_T]) for i, n in enumerate(self.positive)}
            if assembly.nonpositive(rng, self.specs_positive, self.T_range) is not None:
                return "penalty", None
        if not all(v > 0 for v in out[self.n_range : self.n_at_T]) or not all(map(math.isfinite, out[self.n_at_T :])):
            return "plan", None
        loads, afix = plan.loads, None
        if not plan.force_control:
            loads = muscle_strain(plan.protocols, plan.scene, plan.loads)
            if angle:
                s = gauge_sine(self.gauge_alpha, loads)
                if not np.isfinite(loads).all() or ((s <= 0) | (s >= 1)).any():
                    return "plan", None
                afix = alpha_of_sine(s).reshape(-1)  # (the grid's shape; finite: no invalid)
        group = self.group.copy()
        group[self._gr, self._gk] = out[self.n_const : self.n_rows]
        return "ok", (out[: self.n_const], group, loads, afix, values)

    def predict(self, params: dict[str, float], status: bool = True):
        """What :meth:`~tcpa.fitting.plan.Plan.predict` returns at ``params``, the kernel's rows from the generated
        function."""
        plan = self.plan
        self.evaluations += 1
        kind, rows = self._rows(params)
        if kind == "penalty":
            return plan.penalty(status)
        if kind == "plan":
            return plan.evaluate(params, status)
        o = run_kernel(self.problem, self._params(rows), self.G * self.S, self.S, True, DEFAULT_TOL, 50, stop=1)
        return self._finish(params, o, rows[2], status)

    def predict_states(self, params: dict[str, float], states, status: bool = True):
        """What :meth:`~tcpa.fitting.objective.Objective.predict` returns at ``params`` for the
        states ``states`` alone (their paths solved, every other state's rows NaN with status
        NO_CONVERGENCE; the optuna route's first state before the pruner's verdict), or None
        where the statuses before a solve would flag a point (the present path computes those)."""
        plan, obj = self.plan, self.plan.obj
        self.evaluations += 1
        kind, rows = self._rows(params)
        if kind == "penalty":
            return plan.penalty(status)
        if kind == "plan":
            return None
        which = np.asarray(list(states), dtype=np.int64)
        G, S = self.G, self.S
        o = run_kernel(self.problem, self._params(rows, which), which.size * S, S, True, DEFAULT_TOL, 50, stop=1)
        # Onto the whole grid: the other states' points left out (converged, never read).
        pts = (which[:, None] * S + np.arange(S)).ravel()
        st = np.zeros(G * S, dtype=o.status.dtype)
        force = np.zeros(G * S)
        st[pts], force[pts] = o.status, o.force
        strain = np.zeros(G * S) if plan.force_control else self._strain(o, rows[2])
        if plan.force_control:
            strain[pts] = o.strain
        pred, point = plan.finish(lambda: plan.model(params), rows[2], st, force, strain, status)
        off = np.ones(len(obj.states), dtype=bool)
        off[which] = False
        for i in np.flatnonzero(off):
            pred[obj.rows[i]] = np.nan
            if status:
                point[obj.rows[i]] = Status.NO_CONVERGENCE
        return pred, point

    def bound(self, params: dict[str, float], max_iter: int):
        """What :meth:`~tcpa.fitting.objective.Objective.predict` returns with ``exact=False`` at ``params`` (the
        warm-started paths alone, at most ``max_iter`` Newton iterations a point, each path up to
        its first point not plainly converged), or None where the statuses before a solve
        would flag a point (the present path computes those)."""
        plan = self.plan
        self.evaluations += 1
        kind, rows = self._rows(params)
        if kind == "penalty":
            return plan.penalty()
        if kind == "plan":
            return None
        o = run_kernel(self.problem, self._params(rows), self.G * self.S, self.S, True, DEFAULT_TOL, max_iter, stop=2)
        st = o.status.reshape(self.G, self.S)
        ok = np.logical_and.accumulate(st == 0, axis=1).ravel()
        return plan.rows(ok, o.force, self._strain(o, rows[2])), o.status[plan.obj.gather]

    def value_above(self, params: dict[str, float], cap: float) -> tuple[float, bool] | None:
        """What :meth:`~tcpa.fitting.objective.Objective.value_above` returns at ``params`` (the value, or a lower bound
        above ``cap`` from only the stages needed to show it), or None where the statuses before a
        solve would flag a point (the present path computes those)."""
        plan, obj = self.plan, self.plan.obj
        self.evaluations += 1
        kind, rows = self._rows(params)
        if kind == "penalty":
            return float(sum(obj._errors(obj._no_scene()[0]))), True
        if kind == "plan":
            return None
        o = run_kernel(self.problem, self._params(rows), self.G * self.S, self.S, True, DEFAULT_TOL, 50, stop=1)
        e = self._strain(o, rows[2])
        for conv, _, force, strain, pending in plan.stages(lambda: plan.model(params), rows[2], o.status, o.force, e):
            known = np.ones(conv.size, dtype=bool)
            known[pending] = False
            missing = np.where(known[obj.gather], obj.penalty, 0.0)
            b = float(sum(obj._errors(plan.rows(conv & known, force, strain), None, missing)))
            if not pending.size or b > cap:
                return b, not pending.size
        raise AssertionError("unreachable: the last stage leaves no point pending")  # pragma: no cover

    def _params(self, rows, which=None) -> GridParams:
        """The kernel's parameters of one evaluation's generated rows (:meth:`_rows`); ``which``:
        of those states' paths alone."""
        c, group, _, afix, _ = rows
        const = self.const.copy()
        const[self.const_at] = c
        var = self.var_fixed if afix is None else [*self.var_fixed, (self.afix_row, afix)]
        if which is not None:
            G, S = self.G, self.S
            group = group[:, which]
            var = [(j, np.asarray(v).reshape(G, S)[which].ravel()) for j, v in var]
        vv, vr = _stack(var, (self.G if which is None else len(which)) * self.S)
        return GridParams(const, group, self.group_rows, self.step, self.step_rows, vv, vr)

    def _finish(self, params, o, loads, status):
        plan = self.plan
        return plan.finish(lambda: plan.model(params), loads, o.status, o.force, self._strain(o, loads), status)

    def _strain(self, o, loads) -> np.ndarray:
        """The points' strains: the kernel's under force control, else the imposed muscle strains
        (a copy: the points a path leaves are written into it)."""
        return o.strain if self.plan.force_control else np.array(loads, dtype=float).reshape(-1)

    def _angles(self, made: list) -> None:
        """The imposed angle of each set of generated rows ``made`` that is "ok" (:meth:`_rows`
        with ``angle=False``), computed on all sets' loads at once (the same operations, element
        by element), in place; a set whose angle is not admissible becomes ("plan", None)."""
        ok = [m for m, (kind, _) in enumerate(made) if kind == "ok"]
        if self.plan.force_control or not ok:
            return
        L = np.stack([made[m][1][2] for m in ok])
        s = gauge_sine(self.gauge_alpha, L)
        k = len(ok)
        bad = ~np.isfinite(L).reshape(k, -1).all(axis=1) | ((s <= 0) | (s >= 1)).reshape(k, -1).any(axis=1)
        A = alpha_of_sine(s).reshape(k, -1)
        for i, m in enumerate(ok):
            if bad[i]:
                made[m] = ("plan", None)
            else:
                c, group, loads, _, values = made[m][1]
                made[m] = ("ok", (c, group, loads, A[i], values))

    def predict_many(self, params: list[dict[str, float]]) -> list[np.ndarray]:
        """The prediction per data row (:meth:`predict` without the statuses) of each of
        ``params``, their warm-started paths in one call of the kernel: each set's rows held
        per group (its paths), every path solved on its own as it is alone. What is the same
        operation on every set (the imposed angle; the recorded quantity, where the protocol's
        map reads no free value) is computed on all sets at once."""
        plan = self.plan
        self.evaluations += len(params)
        made = [self._rows(p, angle=False) for p in params]
        self._angles(made)
        ok = [m for m, (kind, _) in enumerate(made) if kind == "ok"]
        out: list = [None] * len(params)
        for m, (kind, _) in enumerate(made):
            if kind == "penalty":
                out[m] = plan.penalty(False)[0]
            elif kind == "plan":
                out[m] = plan.evaluate(params[m], False)[0]
        if ok:
            G, S, k = self.G, self.S, len(ok)
            ng, nc = len(self.group_rows), self.n_const
            group = np.empty((ng + nc, k * G))
            for i, m in enumerate(ok):
                c, grp, _, _, _ = made[m][1]
                group[:ng, i * G : (i + 1) * G] = grp
                group[ng:, i * G : (i + 1) * G] = np.asarray(c, dtype=float)[:, None]
            group_rows = np.concatenate([self.group_rows, np.asarray(self.const_at, dtype=np.int64)])
            var = [(j, np.tile(v, k)) for j, v in self.var_fixed]
            if not plan.force_control:
                var.append((self.afix_row, np.concatenate([made[m][1][3] for m in ok])))
            vv, vr = _stack(var, k * G * S)
            P = GridParams(self.const, group, group_rows, self.step, self.step_rows, vv, vr)
            o = run_kernel(self.problem, P, k * G * S, S, True, DEFAULT_TOL, 50, stop=1)
            plain = ~o.status.reshape(k, G * S).any(axis=1)  # every point plainly converged on the paths
            if self.recorded_fixed and plain.any():
                rec = self._recorded_all(o, [made[m][1][2] for m in ok]).reshape(k, G * S)[:, plan.obj.gather]
            rest = []
            for i, m in enumerate(ok):
                if self.recorded_fixed and plain[i]:
                    out[m] = rec[i]  # (Plan.rows of a set whose every point converged)
                    continue
                part, loads = _Part(o, i * G * S, (i + 1) * G * S), made[m][1][2]
                rest.append((m, (params[m], loads, part.status, part.force, self._strain(part, loads), made[m][1][4])))
            for (m, _), pred in zip(rest, plan.finish_many([r for _, r in rest]), strict=True):
                out[m] = pred
        return out

    def _recorded_all(self, o, loads: list) -> np.ndarray:
        """The recorded quantity of every point of a stacked kernel call ``o`` (sets' ``loads``:
        their imposed strains), the protocol's map called once (:attr:`recorded_fixed`)."""
        plan = self.plan
        if plan.force_control:
            return recorded_strain(plan.protocols, plan.scene, o.strain)
        return recorded_force(plan.protocols, plan.scene, o.force)


def _recorded_fixed(plan, traced_scene) -> bool:
    """Whether the protocol effects' map to the recorded quantity reads no free value (it gives
    numbers on the scene whose free values are traced), so that one call maps the points of
    many parameter sets (:meth:`Compiled.predict_many`)."""
    if not plan.protocols:
        return True
    fn = recorded_strain if plan.force_control else recorded_force
    probe = np.linspace(-0.5, 1.5, 2 * plan.shape[0] * plan.shape[1])
    try:
        with np.errstate(all="ignore"):
            whole = fn(plan.protocols, traced_scene, probe)
            halves = [fn(plan.protocols, traced_scene, h) for h in np.split(probe, 2)]
    except Exception:  # noqa: BLE001 - a map that reads a free value as a number, or branches on it
        return False
    if not (isinstance(whole, np.ndarray) and whole.dtype == float and whole.shape == probe.shape):
        return False
    # Point by point (the halves mapped alone give the whole's numbers): no map across points.
    return bool(np.array_equal(np.concatenate(halves), whole, equal_nan=True))


class _Part:
    """The points ``lo`` to ``hi`` of a kernel call's outputs: the fields :meth:`Compiled._finish`
    reads, as views (its stage 2 writes the points it solves again into them: this set's own)."""

    def __init__(self, o, lo: int, hi: int):
        self.status, self.force, self.strain = o.status[lo:hi], o.force[lo:hi], o.strain[lo:hi]


def compile_plan(plan) -> Compiled | None:
    """The compiled plan of ``plan``, or None where a hook cannot be traced (the plan then
    evaluates as it is)."""
    try:
        return Compiled(plan)
    except (TypeError, ValueError, AttributeError):
        return None
