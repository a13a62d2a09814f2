"""The inputs of :func:`~tcpa.solver.api.equilibrium` as a grid of groups x steps, and the statuses
decided before any solve.

The broadcast inputs are laid out as G groups of S steps (the step axis, the path axis if any,
moved last); what varies only by group (a temperature, a geometry) or only by step (a load
ramp) is held once, not per point, and packed so (:func:`pack_grid`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tcpa.effects import fn
from tcpa.effects.base import Quantities
from tcpa.errors import InputError
from tcpa.physics.model import Model, build_model, rest_constants
from tcpa.solver.params import GridParams
from tcpa.solver.params import pack_grid as _pack_rows
from tcpa.solver.problem import Batch, Problem
from tcpa.solver.status import Status

__all__ = ["Grid", "controlled", "input_shape", "pack_grid", "path_axis_index", "pre_status", "prepare", "prepare_grid"]


def controlled(model: Model, force, strain) -> Model:
    """The model under the axial control the keyword asks for: ``force=`` (force control) or
    ``strain=`` (displacement control); the scene's torsional condition is kept."""
    if (force is None) == (strain is None):
        raise InputError("give exactly one of force= [N] (force control) or strain= [-] (displacement control)")
    axial = "force" if force is not None else "displacement"
    if model.scene.boundary.axial == axial:
        return model
    return build_model(model.scene.with_values({"boundary.axial": axial}))


@dataclass
class Grid:
    """The inputs of a batch laid out as G groups x S steps (the step axis, the path axis if
    any, moved last): every field is a scalar or an array of shape (1 or G, 1 or S), so that
    what varies only by group (a temperature, a geometry) or only by step (a load ramp) is held
    once, not per point."""

    shape: tuple  # the broadcast shape of the inputs
    axis: int  # the step axis of ``shape`` (-1 for scalar inputs)
    G: int
    S: int
    T: np.ndarray
    load: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    link: np.ndarray
    alpha_fix: np.ndarray
    rest: Quantities
    Ls: np.ndarray
    Es: np.ndarray

    @property
    def n(self) -> int:
        return self.G * self.S

    def full(self, a) -> np.ndarray:
        """A field at every point (flat, in group-major order)."""
        return np.broadcast_to(np.asarray(a, dtype=float), (self.G, self.S)).ravel()

    def owned(self, a) -> np.ndarray:
        """:meth:`full` as a new array, written in one pass (``full(a).copy()`` takes two where
        ``a`` is broadcast)."""
        out = np.empty((self.G, self.S))
        out[...] = np.asarray(a, dtype=float)
        return out.reshape(-1)

    def at(self, a, idx: np.ndarray, gs=None) -> np.ndarray:
        """A field at the points ``idx`` (``gs``: their (group, step), if known)."""
        a = np.asarray(a, dtype=float)
        if a.ndim == 0 or a.size == 1:  # one value: a read-only view, no copy
            return np.broadcast_to(a.reshape(-1)[0], (idx.size,))
        g, s = np.divmod(idx, self.S) if gs is None else gs
        return a[g if a.shape[0] > 1 else 0, s if a.shape[1] > 1 else 0]

    def batch(self, idx: np.ndarray | None = None) -> Batch:
        """The flat batch of the points ``idx`` (all when None)."""
        idx = np.arange(self.n) if idx is None else np.asarray(idx)
        gs = np.divmod(idx, self.S)
        r = Quantities({k: self.at(v, idx, gs) for k, v in self.rest.items()})
        return Batch(
            T=self.at(self.T, idx, gs),
            force=self.at(self.force, idx, gs),
            torque=self.at(self.torque, idx, gs),
            link=self.at(self.link, idx, gs),
            alpha_fix=self.at(self.alpha_fix, idx, gs),
            rest=r,
            Ls=self.at(self.Ls, idx, gs),
            Es=self.at(self.Es, idx, gs),
        )

    def to_output(self, a: np.ndarray) -> np.ndarray:
        """A flat per-point array in group-major order, back in the inputs' shape."""
        if not self.shape:
            return a.reshape(())
        if self.axis == len(self.shape) - 1:  # the steps are the last axis already
            return a.reshape(self.shape)
        moved = self.shape[: self.axis] + self.shape[self.axis + 1 :] + (self.shape[self.axis],)
        a = a.reshape(moved)
        return np.ascontiguousarray(np.moveaxis(a, -1, self.axis))


def input_shape(sc, temperature, force, strain, torque, end_rotation, rest_helix, rest_state=None) -> tuple:
    """The broadcast shape of the inputs, with the argument named when they do not broadcast."""
    named = {
        "temperature": temperature,
        "force": force,
        "strain": strain,
        "torque": torque,
        "end_rotation": end_rotation,
        **{f"rest_helix[{k!r}]": v for k, v in (rest_helix or {}).items()},
        **{f"rest_state[{k!r}]": v for k, v in (rest_state or {}).items()},
    }
    shapes = {k: np.shape(v) for k, v in named.items() if v is not None}
    try:
        return np.broadcast_shapes(*shapes.values())
    except ValueError:
        raise InputError(
            "the inputs do not broadcast together: " + ", ".join(f"{k} has shape {v}" for k, v in shapes.items())
        ) from None


def prepare_grid(
    model: Model,
    temperature,
    force,
    strain,
    torque,
    end_rotation,
    gauge_alpha,
    rest_helix,
    shape: tuple,
    axis: int | None,
    rest_state: dict | None = None,
) -> Grid:
    """The batch of the broadcast inputs as a :class:`Grid` with step axis ``axis`` (default:
    the last); ``rest_state`` replaces the named rest constants per point (the states a time
    stage carries, :class:`~tcpa.effects.base.StateEffect`)."""
    sc = model.scene
    force_control = sc.boundary.axial == "force"
    nd = len(shape)
    ax = (nd - 1 if axis is None else axis) if nd else -1
    G = math.prod(k for i, k in enumerate(shape) if i != ax) if nd else 1
    S = shape[ax] if nd else 1

    def grid(v):
        a = np.asarray(v, dtype=float)
        if not nd or a.ndim == 0:
            return a.reshape(1, 1)
        if a.ndim == nd == 2 and ax == 1:  # groups x steps already (broadcastable to the shape)
            return a
        a = np.moveaxis(a.reshape((1,) * (nd - a.ndim) + a.shape), ax, -1)
        by_group = any(k > 1 for k in a.shape[:-1])
        target = tuple(k for i, k in enumerate(shape) if i != ax) if by_group else a.shape[:-1]
        a = np.broadcast_to(a, target + (a.shape[-1],))
        return a.reshape(G if by_group else 1, a.shape[-1])

    torque = sc.boundary.torque if torque is None else torque
    end_rotation = sc.boundary.end_rotation if end_rotation is None else end_rotation
    T, load = grid(temperature), grid(force if force_control else strain)
    K, rot = grid(torque), grid(end_rotation)
    geo = dict(rest_helix or {})
    a0, l0, t00 = (None if geo.get(k) is None else grid(geo[k]) for k in ("alpha_0", "l_0", "tau_00"))
    given = a0 is not None or l0 is not None or t00 is not None
    r = rest_constants(sc, a0, l0, t00, effects=model.effects) if given else model.rest
    r = Quantities({k: fn.values(v) for k, v in r.items()})
    for k, v in (rest_state or {}).items():
        r[k] = grid(v)
    ga = r.alpha_0 if gauge_alpha is None else float(gauge_alpha)
    link = r.link_0 + rot / sc.coil.fiber_length
    if force_control:
        R, alpha_fix = load, r.alpha_0
    else:
        R = np.zeros((1, 1))  # no axial load under displacement control
        alpha_fix = imposed_alpha(ga, load)
    if sc.boundary.torsion == "clamped":
        K = np.zeros((1, 1))  # the torque is a reaction there, not a load
    Es = model.energy_scale(r.l_0)
    return Grid(shape, ax, G, S, T, load, R, K, link, alpha_fix, r, r.l_0, Es)


def imposed_alpha(gauge_alpha, strain) -> np.ndarray:
    """The helix angle [rad] a strain imposes from the gauge state's angle (NaN where none)."""
    with np.errstate(invalid="ignore"):
        return alpha_of_sine(gauge_sine(gauge_alpha, strain))


def gauge_sine(gauge_alpha, strain) -> np.ndarray:
    """sin(alpha) a strain imposes from the gauge state's angle (admissible inside 0 .. 1)."""
    return np.sin(gauge_alpha) * (1.0 + strain)


def alpha_of_sine(s) -> np.ndarray:
    """The helix angle [rad] of the sine ``s`` (clipped to -1 .. 1; NaN stays NaN)."""
    return np.arcsin(np.minimum(np.maximum(s, -1.0), 1.0))


def prepare(model: Model, temperature, force, strain, torque, end_rotation, gauge_alpha, rest_helix=None):
    """(shape, flat batch of every point, load, gauge alpha) of the broadcast inputs."""
    shape = input_shape(model.scene, temperature, force, strain, torque, end_rotation, rest_helix)
    g = prepare_grid(model, temperature, force, strain, torque, end_rotation, gauge_alpha, rest_helix, shape, None)
    b = g.batch()
    ga = b.rest.alpha_0 if gauge_alpha is None else np.full(g.n, float(gauge_alpha))
    return shape, b, g.full(g.load), ga


def pre_status(model: Model, p: Problem, g: Grid, gauge_alpha) -> np.ndarray | None:
    """Statuses decided before the solve (int8 per point, -1 where the point is to be solved),
    or None when every point is to be solved (checked on the grid's own, smaller arrays:
    :func:`clean_inputs` and :func:`clean_values`)."""
    if clean_inputs(model, p, g) and clean_values(model, p, g, gauge_alpha):
        return None
    fin = [np.isfinite(a) for a in (g.T, g.load, g.torque, g.link)]
    every = [bool(f.all()) for f in fin]
    with np.errstate(invalid="ignore"):
        impossible = _impossible(model, p, g)
        if not p.force_control:
            s = _gauge_sine(g, gauge_alpha, g.load if every[1] else np.where(fin[1], g.load, 0.0))
            bad_strain = (s <= 0) | (s >= 1)
        else:
            bad_strain = np.zeros((1, 1), dtype=bool)
        outside = model.outside_range(g.T if every[0] else np.where(fin[0], g.T, model.scene.material.T_ref))
    ok = np.broadcast_to(fin[0] & fin[1] & fin[2] & fin[3], (g.G, g.S))
    pre = np.full((g.G, g.S), Status.NONFINITE_INPUT, dtype=np.int8)
    pre[ok] = -1
    pre[ok & np.broadcast_to(outside, (g.G, g.S))] = Status.OUTSIDE_RANGE
    pre[ok & np.broadcast_to(impossible, (g.G, g.S)) & (pre == -1)] = Status.NO_HELICAL_EQUILIBRIUM
    pre[ok & np.broadcast_to(bad_strain, (g.G, g.S)) & (pre == -1)] = Status.INADMISSIBLE
    return pre.ravel()


def clean_inputs(model: Model, p: Problem, g: Grid, coupled: bool | None = None) -> bool:
    """Do the grid's temperatures, end torques and (under force control) loads leave every point
    to be solved: all finite, and no point where a helical equilibrium provably does not exist?
    (What a fit's plan asks once per ``coupled``, whether the energy couples the internal twist,
    default the model's: these do not change with the parameters otherwise.)"""
    fixed = (g.T, g.torque, g.load) if p.force_control else (g.T, g.torque)
    if not all(bool(np.isfinite(a).all()) for a in fixed):
        return False
    with np.errstate(invalid="ignore"):
        return not _impossible(model, p, g, coupled).any()


def clean_values(model: Model, p: Problem, g: Grid, gauge_alpha) -> bool:
    """Do the grid's values that follow the model's (the linking rates, a strain control's
    muscle strains, the rigidities at the temperatures) leave every point to be solved?"""
    if not bool(np.isfinite(g.link).all()):
        return False
    if not p.force_control:
        if not bool(np.isfinite(g.load).all()):
            return False
        with np.errstate(invalid="ignore"):
            s = _gauge_sine(g, gauge_alpha, g.load)
            if ((s <= 0) | (s >= 1)).any():
                return False
    return not model.outside_range(g.T).any()


def _impossible(model: Model, p: Problem, g: Grid, coupled: bool | None = None) -> np.ndarray:
    """Free end, no coupling, normal frame, force control: equilibrium needs K = R l (1 + sin
    alpha), so K and R of one sign (both zero: the degenerate rest state). Where they are not,
    no helical equilibrium exists: say so instead of iterating (``coupled``: whether the energy
    couples the internal twist, default the model's)."""
    coupled = model.twist_coupled() if coupled is None else coupled
    if p.force_control and not p.clamped and not p.material_frame and not coupled:
        return ~((g.torque * g.force > 0) | ((g.torque == 0) & (g.force == 0)))
    return np.zeros((1, 1), dtype=bool)


def _gauge_sine(g: Grid, gauge_alpha, load) -> np.ndarray:
    """sin(alpha) the strain ``load`` imposes from the gauge state (admissible inside 0 .. 1)."""
    return gauge_sine(g.rest.alpha_0 if gauge_alpha is None else float(gauge_alpha), load)


def pack_grid(p: Problem, g: Grid) -> GridParams:
    """The kernel's parameters of a grid: rows per group, per step or per point, as they vary."""
    values = p.row_values(g.T, g.rest, g.force, g.torque, g.link, g.alpha_fix, g.Ls, g.Es)
    return _pack_rows(p.kernel.layout.names, values, g.G, g.S)


def path_axis_index(path_axis, shape: tuple, dims: tuple = ()) -> int | None:
    """``path_axis`` (an axis, or the name of a dimension) as a non-negative axis, checked."""
    if path_axis is None:
        return None
    if isinstance(path_axis, bool) or not isinstance(path_axis, (int, np.integer)):
        raise InputError(
            f"path_axis = {path_axis!r}: expected an axis of the inputs or the name of a dimension "
            f"(dimensions: {', '.join(dims) or 'none'})"
        )
    if not -len(shape) <= path_axis < len(shape):
        raise InputError(
            f"path_axis = {path_axis}: the inputs broadcast to shape {shape}, which has no "
            f"axis {path_axis} (give array inputs with that axis, or path_axis=None)"
        )
    return int(path_axis) % len(shape)
