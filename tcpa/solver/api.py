"""Equilibria of the uniform helix: :func:`~tcpa.solver.api.equilibrium`, a vectorised damped Newton solver
with stability and status.

Newton steps use the gradient divided by the energy scale ``(B + C_tot) / l_0^2`` (the sum of
the scene's rigidities in N m^2 over l_0^2). Convergence is judged on the balance equations of
the specification (section 3) at the returned helix, each on its own terms: every free equation
[N m] over the sum of the magnitudes of its terms plus the elastic moment scale
``(B + C_tot)/l_0``; the residual is the largest of them. A point whose iterate runs off to
``l > 100 l_0`` or to ``alpha -> pi/2`` without meeting that test has run off toward the
straight rod: :attr:`~tcpa.solver.status.Status.STRAIGHTENED` (no helix found). The layers
below are :mod:`tcpa.solver.problem` (one call of the kernel), :mod:`tcpa.solver.grid` (the
inputs as groups x steps) and :mod:`tcpa.solver.continuation` (the fallback).
"""

from __future__ import annotations

import math

import numpy as np

from tcpa.errors import InputError
from tcpa.physics.model import Model, build_model
from tcpa.scene import Scene
from tcpa.solver import labelled
from tcpa.solver.continuation import fall_back
from tcpa.solver.grid import Grid, controlled, input_shape, pack_grid, path_axis_index, pre_status, prepare_grid
from tcpa.solver.problem import Outputs, Problem, run_kernel
from tcpa.solver.result import DEFAULT_TOL, EquilibriumResult, empty_result
from tcpa.solver.status import Status

__all__ = ["DEFAULT_TOL", "EquilibriumResult", "equilibrium"]

#: The kernel's ``stop`` codes of :func:`equilibrium`'s ``path_stop``.
_PATH_STOP = {None: 0, "limit": 1, "failure": 2}


def equilibrium(
    scene: Scene | Model,
    temperature,
    force=None,
    strain=None,
    *,
    torque=None,
    end_rotation=None,
    tol: float = DEFAULT_TOL,
    max_iter: int = 50,
    path_axis: int | None = None,
    gauge_alpha: float | None = None,
    fallback: bool = True,
    rest_helix: dict | None = None,
    path_stop: str | None = None,
    rest_state: dict | None = None,
) -> EquilibriumResult:
    """Equilibria of the scene's helix at every point of the broadcast inputs.

    Parameters
    ----------
    scene : Scene or Model
        The muscle (a model is used as it is).
    temperature : array
        Temperatures [C].
    force : array, optional
        The axial force [N], tension positive, for ``boundary.axial = "force"``.
    strain : array, optional
        The strain [-] from the gauge state, for ``boundary.axial = "displacement"`` (exactly
        one of ``force`` and ``strain``).
    torque : array, optional
        The end torque [N m] of a free end (default ``boundary.torque``).
    end_rotation : array, optional
        The rotation [rad] imposed on a clamped end (default ``boundary.end_rotation``).
    tol : float
        Tolerance on the largest balance equation over its moment scale [-].
    max_iter : int
        Newton iterations per point before the continuation takes over.
    path_axis : int, optional
        Points along this axis form a path solved in order, each warm-started from its
        neighbour; a change of stability along it is reported as ``Status.FOLD``.
    gauge_alpha : float, optional
        The helix angle of the strain gauge state [rad] (default: the as-made rest).
    fallback : bool
        Continue failed points from the unloaded rest state (adaptive homotopy).
    rest_helix : dict, optional
        ``{"alpha_0": [rad], "l_0": [m], "tau_00": [rad/m]}`` arrays that replace the scene's
        as-made helix per point (a design sweep); they broadcast with the other inputs.
    rest_state : dict, optional
        Rest constants carried in time by the scene's state effects
        (:class:`~tcpa.effects.base.StateEffect`, e.g. ``{"tau_0": [rad/m]}`` of the relaxing
        stored twist), per point: they replace the scene's and broadcast with the other inputs.
    path_stop : str, optional
        On paths, leave points unsolved past each path's first limit point (``"limit"``: they
        are marked ``LIMIT_POINT``, for a caller that solves them again on their own) or past
        its first point not plainly converged (``"failure"``: marked ``NO_CONVERGENCE``).

    Returns
    -------
    EquilibriumResult
        Per point the helix (alpha, l, tau), strain, force, end rotation, stability and
        ``status`` (:class:`~tcpa.solver.status.Status`: why a point has no equilibrium), with
        named dimensions and coordinates. Failed points are marked, never raised.

    Raises
    ------
    InputError
        Inputs that do not broadcast, neither or both of ``force`` and ``strain``, a
        ``path_axis`` or ``path_stop`` that does not fit the inputs.
    SceneError
        A scene without the geometry of a coiled muscle.
    """
    stop = _path_stop(path_stop, path_axis)
    setup = _setup(
        scene, temperature, force, strain, torque, end_rotation, gauge_alpha, rest_helix, path_axis, tol, rest_state
    )
    if isinstance(setup, EquilibriumResult):
        return setup
    p, g, pre, dims, coords, warm = setup
    ga = math.nan if gauge_alpha is None else float(gauge_alpha)
    o = run_kernel(p, pack_grid(p, g), g.n, g.S, warm, tol, max_iter, pre=pre, gauge_alpha=ga, stop=stop)
    if fallback:
        fall_back(p, g, o, pre, warm, tol, max_iter, ga)
    res = _to_result(p, g, o, tol)
    res.dims, res.coords = dims, coords
    return res


def _path_stop(path_stop: str | None, path_axis) -> int:
    """The kernel's ``stop`` code of ``path_stop``, checked."""
    stop = _PATH_STOP.get(path_stop)
    if stop is None or (stop and path_axis is None):
        raise InputError(
            f"path_stop = {path_stop!r}: expected None, 'limit' or 'failure', the last two with a path_axis"
        )
    return stop


def _setup(
    scene, temperature, force, strain, torque, end_rotation, gauge_alpha, rest_helix, path_axis, tol, rest_state=None
):
    """(problem, grid, statuses decided before the solve, dims, coords, warm) of one call of
    :func:`equilibrium`, or its (empty) result when the inputs have no points."""
    model = controlled(scene if isinstance(scene, Model) else build_model(scene), force, strain)
    p = Problem(model)
    sc = model.scene
    carried = model.state_names
    for k in rest_state or {}:
        if k not in carried:
            raise InputError(
                f"rest_state[{k!r}]: not a state the scene's effects carry in time "
                f"(carried: {', '.join(carried) or 'none'})"
            )
    shape = input_shape(sc, temperature, force, strain, torque, end_rotation, rest_helix, rest_state)
    named = {
        "temperature": temperature,
        "force": force,
        "strain": strain,
        "torque": torque,
        "end_rotation": end_rotation,
        **(rest_helix or {}),
        **(rest_state or {}),
    }
    dims, coords = labelled.name_dimensions(named, shape)
    path_axis = path_axis_index(
        dims.index(path_axis) if isinstance(path_axis, str) and path_axis in dims else path_axis, shape, dims
    )
    if 0 in shape:
        return empty_result(shape, sc.fiber_area, tol, p.free)
    g = prepare_grid(
        model, temperature, force, strain, torque, end_rotation, gauge_alpha, rest_helix, shape, path_axis, rest_state
    )
    return p, g, pre_status(model, p, g, gauge_alpha), dims, coords, path_axis is not None


def _to_result(p: Problem, g: Grid, o: Outputs, tol: float) -> EquilibriumResult:
    """The kernel's outputs in the inputs' shape (NaN, and an infinite residual, where a point
    has no equilibrium)."""
    c = o.status_counts()
    every = bool(c[Status.CONVERGED] + c[Status.FOLD] == g.n)
    conv = np.ones(g.n, dtype=bool) if every else (o.status == Status.CONVERGED) | (o.status == Status.FOLD)
    if not p.force_control:  # the imposed strain, where there is an equilibrium
        o.strain = g.owned(g.load) if every else np.where(conv, g.full(g.load), np.nan)
    residual = o.residual if every else np.where(conv, o.residual, np.inf)
    out = g.to_output
    sc = p.model.scene
    return EquilibriumResult(
        alpha=out(o.alpha),
        l=out(o.l),
        tau_i=out(o.tau_i),
        torque=out(o.torque),
        force=out(o.force),
        strain=out(o.strain),
        temperature=out(g.owned(g.T)),
        converged=out(conv),
        residual=out(residual),
        iterations=out(o.iterations),
        stable=out(o.stable),
        min_eigenvalue=out(o.min_eig),
        status=out(o.status),
        fiber_area=sc.fiber_area,
        tol=tol,
        free=p.free,
    )
