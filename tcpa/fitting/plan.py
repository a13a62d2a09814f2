"""A fit's evaluation finalized once per objective: from the parameter vector to the weighted
residuals without a scene copy, a pydantic object or a result object per evaluation.

:class:`Plan` is built from an :class:`~tcpa.fitting.objective.Objective` (its *finalize*
boundary, as a simulator is finalized before its loop): the scene under the data's axial
control, its effects, the grid of the data's temperatures and loads, the statuses that do not
depend on the parameters, and the kernel's problem are found there, once; and, where the
effects' hooks can be traced, its compiled form (:mod:`tcpa.fitting.compiled`), which an
evaluation then takes. Without it, an evaluation (:meth:`Plan.evaluate`)

1. writes the parameter vector's scene values into the plan's own copy of the scene (plain
   attribute writes, as the present path's copy skips the field checks: the values stay within
   their bounds);
2. asks the effects' rules (:func:`~tcpa.effects.assembly.rules_broken`): a broken rule is a
   flag, the penalty of every row, never an exception;
3. builds the model of those values (the effects' rigidities and rest constants) and the
   kernel's rows, and runs the compiled kernel on the warm-started paths, each up to its first
   limit point;
4. solves the points the paths did not give plainly converged on their own, with the
   continuation fallback (:func:`~tcpa.solver.api.equilibrium`): a Python path that only those
   points take.

Every number it computes is computed by the same functions, in the same order, as the present
path, so its residuals equal that path's bit for bit (tests/test_plan.py, on every shipped
fit's objective and on generated ones). A scene whose structure a plan does not hold (a freed
value that switches an effect, a boundary condition or a table that is no number) runs the
present path; :attr:`~tcpa.fitting.objective.Objective.path` says which ran.
"""

from __future__ import annotations

import numpy as np

from tcpa.effects import assembly
from tcpa.effects.base import ProtocolEffect
from tcpa.fitting.compiled import PlanUnavailable, compile_plan
from tcpa.physics.model import Model, recorded_force, recorded_strain
from tcpa.solver import Status
from tcpa.solver.api import equilibrium
from tcpa.solver.grid import clean_inputs, clean_values, pack_grid, pre_status, prepare_grid
from tcpa.solver.params import GridParams, _stack
from tcpa.solver.problem import Problem, run_kernel
from tcpa.solver.result import DEFAULT_TOL

__all__ = ["Plan", "PlanUnavailable", "plan_for"]

#: Points in the first call of the re-solves of the points a path leaves (doubling: 4096,
#: 8192, ...; :func:`~tcpa.fitting.objective.path_stages`, :meth:`~tcpa.fitting.plan.Plan.predict`).
FALLBACK_CHUNK = 4096


_CONVERGED, _FOLD = int(Status.CONVERGED), int(Status.FOLD)
#: Scene tables whose values select the structure (the effects, the boundary condition, what a
#: run records): a fit that frees one of their fields runs the present path.
STRUCTURAL = ("model", "boundary", "actuation")


class Plan:
    """One objective's evaluation, finalized (see the module docstring).

    Parameters
    ----------
    obj : Objective
        The objective; its data, states, loads and row map are read once.

    Raises
    ------
    PlanUnavailable
        A freed value in a table that selects the structure (:data:`STRUCTURAL`), or one that is
        not a number.
    """

    def __init__(self, obj, compile: bool = True):
        self.obj = obj
        probe = obj.scene_values(obj.params(np.full(len(obj.names), 0.5)))
        keys = {}
        for key, v in probe.items():
            table, name = key.split(".", 1)
            if table in STRUCTURAL:
                raise PlanUnavailable(f"{key} is freed: it selects the scene's structure")
            if not isinstance(v, float):
                raise PlanUnavailable(f"{key} = {v!r} is no number")
            keys[key] = (table, name)
        self.keys = keys
        axial = "force" if obj.data.measured == "strain" else "displacement"
        scene = obj.base if obj.base.boundary.axial == axial else obj.base.with_values({"boundary.axial": axial})
        self.scene = scene.model_copy(deep=True)  # the plan's own: its values are written in place
        self._copies: list = []
        self._targets: dict[int, list] = {}  # per scene (the plan's and its copies): the tables' dicts
        self.effects = assembly.enabled_effects(self.scene)
        self.protocols = [e for e in self.effects if isinstance(e, ProtocolEffect)]
        self.force_control = axial == "force"
        self.T = np.array(obj.states, dtype=float)[:, None]
        self.shape = obj.loads.shape
        self.loads = obj.loads
        self.evaluations = 0
        self._clean: dict[bool, bool] = {}  # clean_inputs per twist coupling (known once asked)
        self._rows: tuple | None = None
        self.compiled = None
        if compile:
            self.compiled = compile_plan(self)

    # -- one evaluation ----------------------------------------------------------------------
    def model(self, params: dict[str, float], scene=None) -> Model | None:
        """The model of ``params`` on the plan's scene (or on ``scene``, one of its copies), or
        None where the scene breaks a rule of its effects (a rigidity not positive over the
        range, ...): a flag, never an error. The model holds the scene that the next evaluation
        writes: it is used at once."""
        scene = self.scene if scene is None else scene
        self.write(self.values(params), scene)
        if assembly.rules_broken(scene, self.effects) is not None:
            return None
        return Model(scene=scene, effects=self.effects)

    def values(self, params: dict[str, float]) -> dict[str, float]:
        """The scene values of ``params`` (:meth:`~tcpa.fitting.objective.Objective.scene_values`).

        Raises
        ------
        PlanUnavailable
            Values of other names than those the plan was finalized with.
        """
        values = self.obj.scene_values(params)
        if values.keys() != self.keys.keys():
            raise PlanUnavailable(f"the scene values {sorted(values)} are not those the plan holds")
        return values

    def write(self, values: dict[str, float], scene=None) -> None:
        """Write scene values (of :meth:`values`) into the plan's scene, or into ``scene`` (one of
        its copies): plain attribute writes, into the tables' own ``__dict__`` (found once per
        scene: a plain write never replaces a table)."""
        scene = self.scene if scene is None else scene
        at = self._targets.get(id(scene))
        if at is None:
            at = self._targets[id(scene)] = [
                (getattr(scene, table).__dict__, name, key) for key, (table, name) in self.keys.items()
            ]
        for d, name, key in at:
            d[name] = values[key]

    def penalty(self, status: bool = True):
        """What an evaluation gives where the parameters make no admissible scene: every row
        missing (its penalty), with the statuses when ``status``."""
        pred, st = self.obj._no_scene()
        return pred, (st if status else None)

    def models(self, params: list[dict[str, float]]) -> list[Model | None]:
        """:meth:`model` of each of ``params``, each on a copy of the scene of its own (the
        columns of a Jacobian, solved together)."""
        while len(self._copies) < len(params):
            self._copies.append(self.scene.model_copy(deep=True))
        return [self.model(p, sc) for p, sc in zip(params, self._copies, strict=False)]

    def predict(self, params: dict[str, float], status: bool = True):
        """Per data row, the recorded quantity at ``params`` (NaN where a point has no
        equilibrium) and, when ``status``, the point's :class:`~tcpa.solver.status.Status`: what
        :meth:`~tcpa.fitting.objective.Objective.predict` returns, computed on the compiled plan where there is one
        (:mod:`tcpa.fitting.compiled`), else by :meth:`evaluate`."""
        if self.compiled is not None:
            return self.compiled.predict(params, status)
        return self.evaluate(params, status)

    def evaluate(self, params: dict[str, float], status: bool = True):
        """:meth:`predict` with the model and the kernel's rows from the effects' hooks."""
        self.evaluations += 1
        model = self.model(params)
        if model is None:
            return self.penalty(status)
        loads = self.loads if self.force_control else model.muscle_strain(self.loads)
        force, strain = (loads, None) if self.force_control else (None, loads)
        p = Problem(model)
        g = prepare_grid(model, self.T, force, strain, None, None, None, None, self.shape, 1)
        o = run_kernel(p, self._pack(p, g), g.n, g.S, True, DEFAULT_TOL, 50, pre=self._pre(model, p, g), stop=1)
        strain_out = o.strain if self.force_control else g.owned(g.load)
        return self.finish(lambda: model, loads, o.status, o.force, strain_out, status)

    def finish(self, model_of, loads, st, force, strain, status: bool):
        """Per data row, the recorded quantity and (``status``) the status, from the paths'
        statuses ``st``, forces and strains per point; the points not plainly converged are
        solved on their own from rest, with the continuation fallback (the present path's
        stage 2, on the model ``model_of()`` gives)."""
        if not st.any():  # every point plainly converged on the paths (the common case)
            return self.rows(True, force, strain), (st[self.obj.gather] if status else None)
        *_, (conv, st, force, strain, _) = self.stages(model_of, loads, st, force, strain)
        return self.rows(conv, force, strain), (st[self.obj.gather] if status else None)

    def finish_many(self, items: list[tuple]) -> list[np.ndarray]:
        """:meth:`finish` (without the statuses) of each ``(params, loads, statuses, forces,
        strains, scene values)`` of ``items`` (a Jacobian's columns), the points their paths
        left solved in one call (:func:`~tcpa.solver.many.equilibria`: each on the model of its
        own set, on a copy of the scene, the failures continued together; each point's outcome
        that of its own call, as in :meth:`stages`)."""
        from tcpa.solver.many import equilibria

        out: list = [None] * len(items)
        back = []
        for j, (_, _, st, force, strain, values) in enumerate(items):
            if st.any():
                back.append(j)
                continue
            if self.protocols:
                self.write(values)  # (its values in the scene, for the protocol maps)
            out[j] = self.rows(True, force, strain)
        if not back:
            return out
        Tb = np.broadcast_to(self.T, self.shape).ravel()
        todo, state = [], []
        for j, model in zip(back, self.models([items[j][0] for j in back]), strict=True):
            _, loads, st, force, strain, _ = items[j]
            conv, again = _unsettled(st)
            vb = np.broadcast_to(loads, self.shape).ravel()[again]
            todo.append((model, Tb[again], {"force": vb} if self.force_control else {"strain": vb}))
            state.append((j, conv, force, strain, again))
        for (j, conv, force, strain, again), r2 in zip(state, equilibria(todo), strict=True):
            force[again], strain[again], conv[again] = r2.force, r2.strain, r2.converged
            if self.protocols:
                self.write(items[j][5])
            out[j] = self.rows(conv, force, strain)
        return out

    def rows(self, ok, force, strain) -> np.ndarray:
        """Per data row, the recorded quantity of the points' forces and strains where ``ok``
        (NaN elsewhere), through the protocol effects on the plan's scene."""
        protocols, sc = self.protocols, self.scene
        out = recorded_strain(protocols, sc, strain) if self.force_control else recorded_force(protocols, sc, force)
        return np.where(ok, out, np.nan)[self.obj.gather]

    def stages(self, model_of, loads, st, force, strain):
        """The points the paths did not give plainly converged (statuses ``st``), solved on
        their own from rest with the continuation fallback, in chunks of doubling size (the
        present path's stage 2, :func:`~tcpa.fitting.objective.path_stages`, on the model
        ``model_of()`` gives): yields ``(converged, statuses, forces, strains, pending)`` after
        the paths and after each chunk (``pending``: the points not yet final)."""
        conv, again = _unsettled(st)
        yield conv, st, force, strain, again
        if not again.size:
            return
        model = model_of()
        st = st.copy()
        Tb, vb = np.broadcast_to(self.T, self.shape).ravel(), np.broadcast_to(loads, self.shape).ravel()
        size = FALLBACK_CHUNK
        while again.size:
            now, again = again[:size], again[size:]
            r2 = equilibrium(model, Tb[now], **({"force": vb[now]} if self.force_control else {"strain": vb[now]}))
            force[now], strain[now], conv[now], st[now] = r2.force, r2.strain, r2.converged, r2.status
            size *= 2
            yield conv, st, force, strain, again

    def _pre(self, model: Model, p: Problem, g) -> np.ndarray | None:
        """:func:`~tcpa.solver.grid.pre_status` of the grid ``g``, its fixed inputs' part
        (:func:`~tcpa.solver.grid.clean_inputs`) asked once per twist coupling (on or off)."""
        coupled = model.twist_coupled()  # (a coupling constant at zero switches the sign rule on)
        clean = self._clean.get(coupled)
        if clean is None:
            clean = self._clean[coupled] = clean_inputs(model, p, g, coupled)
        if clean and clean_values(model, p, g, None):
            return None
        return pre_status(model, p, g, None)

    def _pack(self, p: Problem, g) -> GridParams:
        """:func:`~tcpa.solver.grid.pack_grid` of ``g`` on the row plan of this structure: the rows
        only effects that are off read are NaN once, the others placed by their shape (one value,
        per group, per step, per point; a uniform row held per group is read as the same
        number)."""
        values = p.row_values(g.T, g.rest, g.force, g.torque, g.link, g.alpha_fix, g.Ls, g.Es)
        if self._rows is None:
            live = tuple(j for j, (_, c, e) in enumerate(p._row_plan()) if c >= 0 or e is not None)
            self._rows = pack_grid(p, g), live
        first, live = self._rows
        names = p.kernel.layout.names
        const = first.const.copy()
        G, S = g.G, g.S
        levels: tuple[list, list, list] = ([], [], [])
        for j in live:
            v = values[names[j]]
            a = v if type(v) is np.ndarray else np.asarray(v, dtype=float)
            if a.size == 1:
                const[j] = a.item() if a.ndim else float(a)
                continue
            if a.ndim < 2:
                a = a.reshape((1,) * (2 - a.ndim) + a.shape)
            const[j] = a.flat[0]
            if a.shape[1] == 1:
                levels[0].append((j, a[:, 0]))
            elif a.shape[0] == 1:
                levels[1].append((j, a[0]))
            else:
                levels[2].append((j, np.broadcast_to(a, (G, S)).ravel()))
        (gv, gr), (sv, sr), (vv, vr) = (_stack(x, w) for x, w in zip(levels, (G, S, G * S), strict=True))
        return GridParams(const, gv, gr, sv, sr, vv, vr)


def _unsettled(st) -> tuple[np.ndarray, np.ndarray]:
    """From the paths' statuses ``st``: which points count as converged (plainly, or past a fold)
    and the flat indices of those not plainly converged (the present path solves them again)."""
    return (st == _CONVERGED) | (st == _FOLD), np.flatnonzero(st != _CONVERGED)


def plan_for(obj, compile: bool = True) -> Plan | None:
    """The plan of ``obj`` (``compile``: with its compiled rows where the hooks can be traced),
    or None where its structure is one a plan does not hold."""
    try:
        return Plan(obj, compile)
    except PlanUnavailable:
        return None
