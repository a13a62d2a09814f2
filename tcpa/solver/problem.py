"""The low-level problem of the solver: one model under one boundary condition, a flat batch of
points, and the compiled kernel called on them.

This is the documented layer below :func:`~tcpa.solver.api.equilibrium` that tools and tests build
on: :class:`Problem` (the coordinates, the kernel's parameters and derivatives), :class:`Batch`
(the loads and rest states of points), :class:`Outputs` (what the kernel writes per point) and
:func:`run_kernel` / :func:`solve_flat` (one call of the kernel).

The solver works in scaled coordinates ``y = (alpha, l / l_0, lambda * l_0)`` where
``lambda = tau_i + 1/l`` is the linking rate (end rotation per fibre length). In these
coordinates every boundary condition of the specification (section 7) fixes a subset of
coordinates: displacement control fixes ``alpha``, a clamped end fixes ``lambda``; the
end-torque work is linear in ``lambda``. With ``model.bending_frame = "material"`` the internal
twist is locked at ``tau_00`` (section 12): the free coordinates are ``alpha`` and ``l`` only,
and a clamped end then also fixes ``l``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from tcpa.effects import assembly
from tcpa.effects.base import Quantities, TermContext, row_value
from tcpa.physics.model import Model
from tcpa.solver.kernel.build import KernelOutputs, SolveOptions, kernel_for
from tcpa.solver.kernel.numerics.constants import PACKED_CORE
from tcpa.solver.params import GridParams, Params, pack
from tcpa.solver.status import N_STATUS

__all__ = ["Batch", "JointProblem", "Outputs", "Problem", "run_kernel", "solve_flat", "stability"]


@dataclass
class Batch:
    """Loads and temperatures of a flat batch of points (1-D arrays).

    Attributes
    ----------
    T : temperature [C]; force : axial force [N]; torque : end torque [N m]; link : linking rate
    a clamped end holds [rad/m]; alpha_fix : helix angle displacement control imposes [rad];
    rest : the as-made rest state per point; Ls : length scale l_0 [m]; Es : energy scale
    (B + C_tot) / l_0^2 [J/m]; P : the kernel's parameters, once built; owner : per point, the
    index of its problem in a :class:`JointProblem` (None: one problem).
    """

    T: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    link: np.ndarray
    alpha_fix: np.ndarray
    rest: Quantities
    Ls: np.ndarray
    Es: np.ndarray
    P: Params | None = None
    owner: np.ndarray | None = None

    def take(self, idx: np.ndarray) -> Batch:
        """The points ``idx`` of this batch."""
        return Batch(
            self.T[idx],
            self.force[idx],
            self.torque[idx],
            self.link[idx],
            self.alpha_fix[idx],
            self.rest.take(idx),
            self.Ls[idx],
            self.Es[idx],
            None if self.P is None else self.P.take(idx),
            None if self.owner is None else self.owner[idx],
        )

    def toward(self, t: np.ndarray, T_ref) -> Batch:
        """The homotopy from the unloaded rest state (t = 0) to this batch (t = 1); ``T_ref``: the
        reference temperature [C] (per point, or one), where the homotopy starts."""
        r = self.rest
        return Batch(
            T_ref + t * (self.T - T_ref),
            t * self.force,
            t * self.torque,
            r.link_0 + t * (self.link - r.link_0),
            r.alpha_0 + t * (self.alpha_fix - r.alpha_0),
            r,
            self.Ls,
            self.Es,
            None,
            self.owner,
        )

    @classmethod
    def joined(cls, batches: list[Batch]) -> Batch:
        """The points of ``batches`` one after another, each owned by its batch's index (the
        batch of a :class:`JointProblem` of their problems, in the same order)."""

        def cat(f: str) -> np.ndarray:
            return np.concatenate([getattr(b, f) for b in batches])

        rest = Quantities({k: np.concatenate([b.rest[k] for b in batches]) for k in batches[0].rest})
        owner = np.repeat(np.arange(len(batches)), [b.T.shape[0] for b in batches])
        return cls(
            cat("T"),
            cat("force"),
            cat("torque"),
            cat("link"),
            cat("alpha_fix"),
            rest,
            cat("Ls"),
            cat("Es"),
            None,
            owner,
        )


class Problem:
    """The coordinates of one model and boundary condition; derivatives come from the model's
    compiled kernel (:mod:`tcpa.solver.kernel`), which holds every registered effect; the bits
    of this model's effects select what it evaluates.

    Attributes
    ----------
    model : the :class:`~tcpa.physics.model.Model`
    force_control, clamped : the boundary conditions
    flags : ``(force_control, clamped, mask)``, the kernel's run-time switches
    free : the free coordinates (0: alpha, 1: y1 = l/l_0, 2: y2 = link l_0)
    """

    def __init__(self, model: Model):
        self.model = model
        sc = model.scene
        self.kernel = kernel_for()  # the registered effects' kernel (one per registry version)
        self.material_frame = model.locks_internal_twist
        self.force_control = sc.boundary.axial == "force"
        self.clamped = sc.boundary.torsion == "clamped"
        self.mask = self.kernel.mask(model.effects)  # the bits of the model's effects: exactly these run
        self.flags = (self.force_control, self.clamped, self.mask)
        # The free coordinates as the kernel chooses them (one rule, compiled; numba is imported
        # with the first problem, not with the package).
        self.free = _free_coordinates(self.flags)

    def reference_temperature(self, b: Batch) -> float | np.ndarray:
        """T_ref [C] of the points of ``b``: where a fallback's homotopy starts."""
        return self.model.scene.material.T_ref

    def coords(self, alpha, l, tau_i, b: Batch) -> np.ndarray:
        """Scaled coordinates y (3, n) of the helix (alpha [rad], l [m], tau_i [rad/m])."""
        return np.stack([alpha, l / b.Ls, (tau_i + 1.0 / l) * b.Ls])

    def start(self, b: Batch) -> np.ndarray:
        """The as-made rest helix adapted to the fixed coordinates of each point (y, (3, n))."""
        r = b.rest
        alpha = b.alpha_fix if not self.force_control else r.alpha_0.copy()
        l = r.l_0.copy()
        if self.material_frame and self.clamped:
            l = 1.0 / (b.link - r.tau_00)
        link = b.link if self.clamped else r.link_0
        return np.stack([alpha, l / b.Ls, link * b.Ls])

    def matrix(self, b: Batch) -> Params:
        """The kernel's per-point parameters, built once per batch."""
        if b.P is None:
            b.P = pack(
                self.kernel.layout.names,
                self.row_values(b.T, b.rest, b.force, b.torque, b.link, b.alpha_fix, b.Ls, b.Es),
            )
        return b.P

    def row_values(self, T, rest, force, torque, link, alpha_fix, Ls, Es) -> dict:
        """Every row of the kernel's layout at the points: the core rows from the loads and the
        as-made helix; the others from the model (rigidities and rest constants at ``T``, the
        effects' scene constants). Rows only effects that are off read are NaN: never read (the
        rows the kernel derives per point too)."""
        model = self.model
        with np.errstate(invalid="ignore", over="ignore"):  # non-finite inputs: their points are flagged
            ctx = TermContext(
                rig=model.rigidities(T, rest),
                rest=model.rest_at(rest, T),
                scene=model.scene,
                force=force,
                torque=torque,
                temperature=T,
            )
        core = (rest.alpha_0, rest.l_0, rest.tau_00, rest.link_0, force, torque, link, alpha_fix, Ls, Es)
        return {
            n: core[c] if c >= 0 else (np.nan if e is None else row_value(n, ctx, e)) for n, c, e in self._row_plan()
        }

    def _row_plan(self) -> tuple[tuple[str, int, Any], ...]:
        """Per row of the kernel's layout: its name, its place in ``PACKED_CORE`` (-1: none), and the
        effect that reads it (None: a core row, or one only effects that are off read); one plan
        per kernel and set of effects (every fit evaluation is a new problem of the same ones)."""
        plan = self.__dict__.get("_plan")
        if plan is None:
            plan = self._plan = _row_plan(self.kernel, self.model)
        return plan

    def derivatives(self, y: np.ndarray, b: Batch) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Scaled gradient (3, n) and Hessian (3, 3, n) in y, the helix x (3, n), and the elastic
        dU/d(alpha, l) (2, n)."""
        PC, PV, VI = self.matrix(b).args
        W = self.kernel.derivatives(np.ascontiguousarray(y, dtype=float), PC, PV, VI, *self.flags)
        g = W[0:3]
        H = np.empty((3, 3, y.shape[1]))
        for (i, j), k in {(0, 0): 3, (1, 1): 4, (2, 2): 5, (0, 1): 6, (0, 2): 7, (1, 2): 8}.items():
            H[i, j] = H[j, i] = W[k]
        return g, H, W[9:12], W[12:14]


class JointProblem(Problem):
    """Several problems of one kernel and one boundary condition as one, for flat batches whose
    points each carry the index of their problem (:attr:`Batch.owner`, in increasing order:
    :meth:`Batch.joined`): every point reads the kernel's rows its own problem gives it, so its
    solution is the one it has alone. A fallback continues the failed points of several calls
    together (:func:`~tcpa.solver.continuation.fall_back_joint`) at the Python cost of one."""

    def __init__(self, problems: list[Problem]):
        p0 = problems[0]
        self.problems = problems  # (no model of its own: each point's rows come from its problem)
        self.kernel, self.flags, self.free, self.mask = p0.kernel, p0.flags, p0.free, p0.mask
        self.material_frame, self.force_control, self.clamped = p0.material_frame, p0.force_control, p0.clamped
        self._T_ref = np.array([p.model.scene.material.T_ref for p in problems])

    def reference_temperature(self, b: Batch) -> np.ndarray:
        assert b.owner is not None
        return self._T_ref[b.owner]

    def row_values(self, T, rest, force, torque, link, alpha_fix, Ls, Es) -> dict:
        raise TypeError("a joint problem's rows come from each point's own problem: use matrix(batch)")

    def matrix(self, b: Batch) -> Params:
        """The kernel's per-point parameters, each point's from its own problem."""
        if b.P is None:
            assert b.owner is not None
            n = b.T.shape[0]
            edges = np.searchsorted(b.owner, np.arange(len(self.problems) + 1))
            merged: dict[str, np.ndarray] = {}
            for m, p in enumerate(self.problems):
                s = slice(int(edges[m]), int(edges[m + 1]))
                if s.start == s.stop:
                    continue
                vals = p.row_values(
                    b.T[s], b.rest.take(s), b.force[s], b.torque[s], b.link[s], b.alpha_fix[s], b.Ls[s], b.Es[s]
                )
                for k, v in vals.items():
                    a = merged.get(k)
                    if a is None:
                        a = merged[k] = np.empty(n)
                    a[s] = v
            b.P = pack(self.kernel.layout.names, merged)
        return b.P


@dataclass
class Outputs:
    """What the kernel writes per point (see :class:`~tcpa.solver.kernel.build.KernelOutputs`),
    and ``counts`` (chunks, statuses): the points of each status, counted per chunk."""

    Y: np.ndarray
    alpha: np.ndarray
    l: np.ndarray
    tau_i: np.ndarray
    torque: np.ndarray
    force: np.ndarray
    strain: np.ndarray
    residual: np.ndarray
    iterations: np.ndarray
    status: np.ndarray
    min_eig: np.ndarray
    neg: np.ndarray
    stable: np.ndarray
    counts: np.ndarray = field(default_factory=lambda: np.zeros((256, N_STATUS), dtype=np.int64))

    #: The per-point fields that :meth:`put` copies.
    POINT_FIELDS = (
        "alpha",
        "l",
        "tau_i",
        "torque",
        "force",
        "strain",
        "residual",
        "status",
        "min_eig",
        "neg",
        "stable",
    )

    @classmethod
    def empty(cls, n: int, with_y: bool) -> Outputs:
        """Uninitialised outputs of ``n`` points (``Y`` of no columns unless ``with_y``)."""
        return cls(*KernelOutputs.empty(n, with_y))

    @property
    def kernel(self) -> KernelOutputs:
        """The per-point arrays, as the kernel takes them."""
        return KernelOutputs(*(getattr(self, name) for name in _KERNEL_FIELDS))

    def status_counts(self) -> np.ndarray:
        """Points per status code, as the kernel counted them (kept up to date by :meth:`put`)."""
        return self.counts.sum(axis=0)

    def put(self, idx: np.ndarray, other: Outputs, sel=slice(None)) -> None:
        """Copy ``other``'s points ``sel`` into this one's points ``idx``."""
        old = np.bincount(self.status[idx], minlength=N_STATUS)
        for f in self.POINT_FIELDS:
            getattr(self, f)[idx] = getattr(other, f)[sel]
        self.recount(old, idx)

    def recount(self, old: np.ndarray, idx: np.ndarray) -> None:
        """Update the counts after the statuses of points ``idx`` (``old``: their former counts)
        changed."""
        self.counts[0] += np.bincount(self.status[idx], minlength=N_STATUS) - old


_NO_PRE = np.empty(0, dtype=np.int8)
_FREE: dict[tuple, tuple[int, ...]] = {}
#: The row plans made (:meth:`Problem._row_plan`), by the ids of the kernel and of the effects'
#: parts (:func:`~tcpa.effects.assembly.parts_of`, kept there; the kernel is kept here).
_PLANS: dict[tuple[int, int], tuple] = {}


def _row_plan(kernel, model: Model) -> tuple[tuple[str, int, Any], ...]:
    """:meth:`Problem._row_plan` of ``model`` under ``kernel``."""
    key = (id(kernel), id(assembly.parts_of(model.effects)))
    hit = _PLANS.get(key)
    if hit is None:
        readers = {r: e for e in model.strain_effects for r in e.rows}
        plan = tuple((n, PACKED_CORE.index(n) if n in PACKED_CORE else -1, readers.get(n)) for n in kernel.layout.names)
        hit = _PLANS[key] = (kernel, plan)
    return hit[1]


def _free_coordinates(flags: tuple) -> tuple[int, ...]:
    """The free coordinates of the kernel's flags, as the kernel chooses them (its one rule,
    run here as Python: calling the compiled function would load it from numba's cache on its
    own; asked once per flags)."""
    free = _FREE.get(flags)
    if free is None:
        from tcpa.solver.kernel.numerics.linalg import free_set

        f, nf = free_set.py_func(*flags)
        free = _FREE[flags] = tuple(int(x) for x in f[:nf])
    return free


#: The fields of :class:`Outputs` the kernel writes, in :class:`KernelOutputs`' order.
_KERNEL_FIELDS = tuple(f.name for f in fields(Outputs) if f.name != "counts")


def run_kernel(
    p: Problem,
    P: GridParams,
    n: int,
    n_steps: int,
    warm: bool,
    tol: float,
    max_iter: int,
    y: np.ndarray | None = None,
    pre: np.ndarray | None = None,
    gauge_alpha: float = math.nan,
    stop: int = 0,
) -> Outputs:
    """One call of the kernel on n points in groups of ``n_steps``.

    Parameters
    ----------
    p : the problem; P : its parameters at the points (:class:`~tcpa.solver.params.GridParams`)
    n, n_steps : points, and points per group (a path when ``warm``)
    warm : start each point of a group from its predecessors' solutions
    tol : tolerance on the balance norm [-]; max_iter : Newton iterations (0: inspect the start)
    y : starts (3, n) in scaled coordinates (default: the as-made rest helix); the final
        iterates are written back into the result's ``Y``
    pre : int8 statuses decided before the solve (-1: solve the point)
    gauge_alpha : gauge helix angle of the strain output [rad] (NaN: the as-made angle)
    stop : on paths, 0 solves every point; 1 stops each path at its first limit point; 2 at its
        first point not plainly converged
    """
    out = Outputs.empty(n, y is not None)
    if y is not None:
        out.Y[:] = y
    if n:
        opts = SolveOptions(
            _NO_PRE if pre is None else pre, float(gauge_alpha), *p.flags, float(tol), int(max_iter), int(stop)
        )
        p.kernel.solve(int(n_steps), bool(warm), y is not None, P.args, opts, out.kernel, out.counts)
    return out


def solve_flat(p: Problem, b: Batch, y: np.ndarray, tol: float, max_iter: int, gauge_alpha=math.nan) -> Outputs:
    """Damped Newton from ``y`` (3, n) at every point of the flat batch ``b`` (no warm start)."""
    return run_kernel(
        p,
        GridParams.flat(p.matrix(b)),
        b.T.shape[0],
        1,
        False,
        tol,
        max_iter,
        y=np.ascontiguousarray(y, dtype=float),
        gauge_alpha=gauge_alpha,
    )


def stability(p: Problem, y: np.ndarray, b: Batch) -> tuple[np.ndarray, np.ndarray]:
    """Smallest scaled Hessian eigenvalue and negative count at y (no iteration)."""
    o = solve_flat(p, b, y, 0.0, 0)
    return o.min_eig, o.neg
