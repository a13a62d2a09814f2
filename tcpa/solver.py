"""Equilibria of the uniform helix: a vectorised damped Newton solver with stability and status.

The solver works in scaled coordinates ``y = (alpha, l / l_0, lambda * l_0)`` where
``lambda = tau_i + 1/l`` is the linking rate (end rotation per fibre length). In these
coordinates every boundary condition of MODEL.md section 7 fixes a subset of coordinates:
displacement control fixes ``alpha``, a clamped end fixes ``lambda``; the end-torque work is
linear in ``lambda``. With ``model.bending_frame = "material"`` the internal twist is locked at
``tau_00`` (MODEL.md section 12): the free coordinates are ``alpha`` and ``l`` only, and a
clamped end then also fixes ``l``.

Newton steps use the gradient divided by the energy scale ``(B + C_tot) / l_0^2``. Convergence
is judged on the balance equations of MODEL.md section 3 at the returned helix, in physical
units: every free equation is a moment [N m], divided by the moment scale ``(B + C_tot)/l_0 +
|R| l + |K|`` (the scene's rigidities and the imposed loads); the residual is the largest of
them. A point whose iterate runs off to ``l > 100 l_0`` or to ``alpha -> pi/2`` without meeting
that test has run off toward the straight rod: :attr:`Status.STRAIGHTENED` (no helix found).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .effects.base import TermContext
from .effects.rows import value as row_value
from .model import Model, RestConstants, build_model, rest_constants
from .params import Params, one_value as _one_value, pack  # noqa: F401  (Params, pack re-exported)
from .scene import Scene

#: Default residual tolerance (scaled gradient). Newton converges quadratically, so the last
#: iteration costs little; see ``tcpa accuracy`` for the measured curve behind this choice.
DEFAULT_TOL = 1e-10
_HALF_PI = 0.5 * math.pi


from .status import STATUS_TEXT, Status  # noqa: E402,F401  (re-exported)


@dataclass
class EquilibriumResult:
    """Equilibria at every point, with per-point convergence, stability and status.

    alpha [rad], l [m], tau_i [rad/m], torque [N m] (end torque; the reaction on a clamped end),
    force [N] (the reaction under displacement control), strain [-] from the gauge state,
    temperature [C], residual [-] (largest balance equation over the moment scale), iterations, stable (minimum of the energy
    in the free directions), min_eigenvalue [-] (scaled Hessian; +inf when no direction is free),
    status (:class:`Status` codes).
    """

    alpha: np.ndarray
    l: np.ndarray
    tau_i: np.ndarray
    torque: np.ndarray
    force: np.ndarray
    strain: np.ndarray
    temperature: np.ndarray
    converged: np.ndarray
    residual: np.ndarray
    iterations: np.ndarray
    stable: np.ndarray
    min_eigenvalue: np.ndarray
    status: np.ndarray
    fiber_diameter: float = 0.0
    tol: float = DEFAULT_TOL
    free: tuple[int, ...] = field(default=())

    @property
    def ok(self) -> np.ndarray:
        """Points with a usable equilibrium (converged, possibly past a fold)."""
        return self.converged

    @property
    def stress(self) -> np.ndarray:
        """Axial force over the fibre cross-section [Pa]."""
        return self.force / (math.pi * self.fiber_diameter**2 / 4.0)

    @property
    def coil_radius(self) -> np.ndarray:
        return self.l * np.cos(self.alpha)

    @property
    def status_text(self) -> np.ndarray:
        return np.vectorize(lambda s: STATUS_TEXT[Status(int(s))])(self.status)


@dataclass
class _Batch:
    """Loads and temperatures of a flat batch of points (1-D arrays)."""

    T: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    link: np.ndarray
    alpha_fix: np.ndarray
    rest: RestConstants  # one rest state per point (1-D arrays)
    Ls: np.ndarray  # length scale l_0 [m]
    Es: np.ndarray  # energy scale (B + C_tot) / l_0^2 [J/m]
    P: "Params | None" = None  # the kernel's parameters, once built

    def take(self, idx: np.ndarray) -> "_Batch":
        return _Batch(self.T[idx], self.force[idx], self.torque[idx], self.link[idx],
                      self.alpha_fix[idx], self.rest.take(idx), self.Ls[idx], self.Es[idx],
                      None if self.P is None else self.P.take(idx))

    def toward(self, t: np.ndarray, model: Model) -> "_Batch":
        """The homotopy from the unloaded rest state (t = 0) to this batch (t = 1)."""
        r, T_ref = self.rest, model.scene.material.T_ref
        return _Batch(T_ref + t * (self.T - T_ref), t * self.force, t * self.torque,
                      r.link_0 + t * (self.link - r.link_0),
                      r.alpha_0 + t * (self.alpha_fix - r.alpha_0), r, self.Ls, self.Es)


class _Problem:
    """Coordinates of one model and boundary condition; derivatives come from the model's
    compiled kernel (:mod:`tcpa.kernel`), which holds exactly the effects the scene names."""

    def __init__(self, model: Model):
        self.model = model
        sc = model.scene
        self.kernel = model.kernel
        self.material_frame = model.material_frame
        self.force_control = sc.boundary.axial == "force"
        self.clamped = sc.boundary.torsion == "clamped"
        free = []
        if self.force_control:
            free.append(0)
        if not (self.material_frame and self.clamped):
            free.append(1)
        if not self.material_frame and not self.clamped:
            free.append(2)
        self.free = tuple(free)
        # Run-time arguments of the kernel: the boundary conditions and the bits of the effects.
        self.mask = model.kernel_mask
        self.flags = (self.force_control, self.clamped, self.mask)

    # -- coordinates ---------------------------------------------------------------------
    def helix(self, y: np.ndarray, b: _Batch) -> np.ndarray:
        """Helix variables x = (alpha, l, tau_i) of scaled coordinates y."""
        l = b.Ls * y[1]
        if self.material_frame:
            ti = b.rest.tau_00 * np.ones_like(l)
        else:
            with np.errstate(divide="ignore", invalid="ignore"):  # failed iterates (l = 0): masked later
                ti = y[2] / b.Ls - 1.0 / l
        return np.stack([y[0], l, ti])

    def coords(self, alpha, l, tau_i, b: _Batch) -> np.ndarray:
        return np.stack([alpha, l / b.Ls, (tau_i + 1.0 / l) * b.Ls])

    def start(self, b: _Batch) -> np.ndarray:
        """The as-made rest helix adapted to the fixed coordinates of each point."""
        r = b.rest
        alpha = b.alpha_fix if not self.force_control else r.alpha_0.copy()
        l = r.l_0.copy()
        if self.material_frame and self.clamped:
            l = 1.0 / (b.link - r.tau_00)
        link = b.link if self.clamped else r.link_0
        return np.stack([alpha, l / b.Ls, link * b.Ls])

    # -- the kernel's inputs -----------------------------------------------------------------
    def matrix(self, b: _Batch) -> "Params":
        """The kernel's per-point parameters, built once per batch."""
        if b.P is None:
            b.P = self._pack(b)
        return b.P

    def _pack(self, b: _Batch) -> "Params":
        return pack_batch(self.model, self.kernel.layout.names, b.T, b.rest, b.force, b.torque, b.link,
                          b.alpha_fix, b.Ls, b.Es, read=self.kernel.rows_read(self.mask))

    def derivatives(self, y: np.ndarray, b: _Batch):
        """Scaled gradient (3, n) and Hessian (3, 3, n) in y, the helix x, and dU/d(alpha, l)."""
        W = self.kernel.derivatives(np.ascontiguousarray(y, dtype=float), *self.matrix(b).args, *self.flags)
        g = W[0:3]
        H = np.empty((3, 3, y.shape[1]))
        for (i, j), k in {(0, 0): 3, (1, 1): 4, (2, 2): 5, (0, 1): 6, (0, 2): 7, (1, 2): 8}.items():
            H[i, j] = H[j, i] = W[k]
        return g, H, W[9:12], W[12:14]


def pack_batch(model: Model, names, T, rest, force, torque, link, alpha_fix, Ls, Es, read=None) -> Params:
    """The kernel parameters of a batch: the core rows from the loads and the as-made helix,
    every other row of the layout from the model (rigidities at ``T``, rest constants, coupling)
    or from the effect that provides it. Rows not in ``read`` (those only effects that are off
    read) are NaN: the kernel never reads them."""
    core = {"A0": rest.alpha_0, "L0": rest.l_0, "T00": rest.tau_00, "LINK0": rest.link_0, "R": force,
            "K": torque, "LINK": link, "AFIX": alpha_fix, "LS": Ls, "ES": Es}
    sc = model.scene
    ctx = TermContext(rig=model.rigidities(T), rest=model.rest_at(rest, T), coupling=sc.coupling, force=force,
                      torque=torque, scene=sc, temperature=T)
    values = {n: core[n] if n in core else (row_value(n, ctx) if read is None or n in read else np.nan)
              for n in names}
    return pack(tuple(names), values)


def _newton(p: _Problem, b: _Batch, y: np.ndarray, tol: float, max_iter: int):
    """Damped Newton on the free coordinates of every point (compiled, parallel over points).

    Returns (y, residual, iterations, converged, finite).
    """
    n = y.shape[1]
    Y = np.array(y, dtype=float, order="C", copy=True)
    res = np.empty(n)
    its = np.empty(n, dtype=np.int64)
    conv = np.empty(n, dtype=np.bool_)
    finite = np.empty(n, dtype=np.bool_)
    if n:
        p.kernel.newton(Y, *p.matrix(b).args, *p.flags, float(tol), int(max_iter), res, its, conv, finite)
    return Y, res, its, conv, finite


def _inspect(p: _Problem, y: np.ndarray, b: _Batch):
    """Helix variables, elastic gradient (dU/dalpha, dU/dl), smallest scaled Hessian eigenvalue
    in the free directions (+inf when none is free) and the number of negative ones."""
    n = y.shape[1]
    X, GE = np.empty((3, n)), np.empty((2, n))
    eig, neg = np.empty(n), np.empty(n, dtype=np.int64)
    if n:
        p.kernel.inspect(np.ascontiguousarray(y, dtype=float), *p.matrix(b).args, *p.flags, X, GE, eig, neg)
    return X, GE, eig, neg


def _stability(p: _Problem, y: np.ndarray, b: _Batch):
    _, _, eig, neg = _inspect(p, y, b)
    return eig, neg


_STRAIGHT = 1e-4  # [rad] margin below pi/2 where a helix counts as straightened
_RUNAWAY = 100.0  # l / l_0 beyond which an unconverged coil is running off to the straight rod
_STABLE_EPS = 1e-9  # scaled eigenvalues are O(1); a zero mode shows as ~1e-16


def _classify(p: _Problem, y, b: _Batch, conv, x=None):
    x = p.helix(y, b) if x is None else x
    # Within 1e-4 rad of pi/2 the coil has straightened: every equation carries a factor
    # cos(alpha), so a small residual there no longer certifies a helical equilibrium.
    admissible = (x[0] > 0) & (x[0] < _HALF_PI - _STRAIGHT) & (x[1] > 0) & np.all(np.isfinite(x), axis=0)
    status = np.full(y.shape[1], Status.NO_CONVERGENCE, dtype=np.int8)
    status[conv & admissible] = Status.CONVERGED
    status[conv & ~admissible] = Status.INADMISSIBLE
    # Not converged but pushed out of the domain (alpha -> 0, l -> 0): no admissible helix.
    edge = ~conv & ((x[0] <= 1e-6) | ~np.isfinite(x[1]) | (x[1] <= 0))
    status[edge] = Status.INADMISSIBLE
    # Run off toward the straight rod (l without bound, or alpha at pi/2): say so.
    with np.errstate(invalid="ignore"):
        straight = (x[0] >= _HALF_PI - _STRAIGHT) | (y[1] > _RUNAWAY)
    status[(~conv | ~admissible) & straight & ~np.isnan(y[1])] = Status.STRAIGHTENED
    return status


def _continuation(p: _Problem, b: _Batch, tol: float, max_iter: int, max_steps: int = 40,
                  dt_min: float = 5e-3):
    """Adaptive homotopy from the unloaded rest state to each point (the fallback path).

    Returns (y, res, iterations, converged, fold) where ``fold`` flags a change of the number of
    negative Hessian eigenvalues along the way (a fold or branch point was passed).
    """
    n = b.T.shape[0]
    t = np.zeros(n)
    dt = np.full(n, 0.125)
    y = p.start(b.toward(t, p.model))
    res = np.full(n, np.inf)
    its = np.zeros(n, dtype=np.int64)
    failed = np.zeros(n, dtype=bool)
    fold = np.zeros(n, dtype=bool)
    _, neg_prev = _stability(p, y, b.toward(t, p.model))
    for _ in range(max_steps):
        act = np.flatnonzero((t < 1.0) & ~failed)
        if act.size == 0:
            break
        tt = np.minimum(t[act] + dt[act], 1.0)
        bt = b.take(act).toward(tt, p.model)
        ys, r, it, c, _ = _newton(p, bt, y[:, act], tol, min(max_iter, 15))
        its[act] += it
        if c.any():
            ok = act[c]
            y[:, ok], t[ok], res[ok] = ys[:, c], tt[c], r[c]
            dt[ok] = np.minimum(dt[ok] * 1.5, 0.5)
            _, neg = _stability(p, ys[:, c], bt.take(np.flatnonzero(c)))
            fold[ok] |= neg != neg_prev[ok]
            neg_prev[ok] = neg
        bad = act[~c]
        dt[bad] *= 0.25
        failed[bad[dt[bad] < dt_min]] = True
    conv = (t >= 1.0) & ~failed
    res[~conv] = np.inf
    return y, res, its, conv, fold


def _flat_view(a: np.ndarray) -> np.ndarray:
    """a as a flat array: a read-only view when it holds one value broadcast, else a copy."""
    if _one_value(a):
        return np.broadcast_to(np.asarray(a).flat[0], (a.size,))
    return a.ravel().copy()


def _lazy(fn, *arrs):
    """fn of flat arrays, computed once when every input holds one value broadcast."""
    if all(_one_value(a) for a in arrs):
        n = max(a.size for a in arrs)
        return np.broadcast_to(fn(*(np.asarray(a).flat[0] for a in arrs)), (n,))
    return fn(*arrs)


def _check_load_args(sc, force, strain) -> None:
    if sc.boundary.axial == "force" and (force is None or strain is not None):
        raise ValueError("boundary.axial = 'force': give force= (not strain=)")
    if sc.boundary.axial != "force" and (strain is None or force is not None):
        raise ValueError("boundary.axial = 'displacement': give strain= (not force=)")


def _prepare(model: Model, temperature, force, strain, torque, end_rotation, gauge_alpha,
             rest_helix=None):
    sc = model.scene
    force_control = sc.boundary.axial == "force"
    _check_load_args(sc, force, strain)
    torque = sc.boundary.torque if torque is None else torque
    end_rotation = sc.boundary.end_rotation if end_rotation is None else end_rotation
    load = force if force_control else strain
    geo = dict(rest_helix or {})
    extra = [geo.get(k) for k in ("alpha_0", "l_0", "tau_00")]
    given = [v for v in extra if v is not None]
    arrs = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (temperature, load, torque, end_rotation, *given)))
    shape = arrs[0].shape
    T, load = (a.ravel().copy() for a in arrs[:2])
    K, rot = (_flat_view(a) for a in arrs[2:4])
    it = iter(a.ravel().copy() for a in arrs[4:])
    extra = [None if v is None else next(it) for v in extra]
    if given:
        r = rest_constants(sc, *extra).broadcast(T.size)
    else:
        r = model.rest.broadcast(T.size)
    ga = r.alpha_0 if gauge_alpha is None else np.full(T.size, float(gauge_alpha))
    link = _lazy(lambda a, b: a + b / sc.geometry.fiber_length, r.link_0, rot)
    if force_control:
        R, alpha_fix = load, r.alpha_0
    else:
        R = np.broadcast_to(0.0, T.shape)  # no axial load under displacement control
        with np.errstate(invalid="ignore"):
            alpha_fix = np.arcsin(np.clip(np.sin(ga) * (1.0 + load), -1, 1))
    if sc.boundary.torsion == "clamped":
        K = np.broadcast_to(0.0, T.shape)  # the torque is a reaction there, not a load
    m = sc.material
    Es = _lazy(lambda l0: (m.bending_rigidity + m.torsional_rigidity) / l0**2, r.l_0)
    return shape, _Batch(T, R, K, link, alpha_fix, r, r.l_0, Es), load, ga


def equilibrium(scene: Scene | Model, temperature, force=None, strain=None, *, torque=None,
                end_rotation=None, tol: float = DEFAULT_TOL, max_iter: int = 50,
                path_axis: int | None = None, gauge_alpha: float | None = None,
                fallback: bool = True, rest_helix: dict | None = None) -> EquilibriumResult:
    """Equilibria of the scene's helix at every point of the broadcast inputs.

    Parameters
    ----------
    scene : Scene or Model
    temperature : array, [C]
    force : array, [N]; for ``boundary.axial = "force"`` (tension positive)
    strain : array, [-]; for ``boundary.axial = "displacement"``, from the gauge state
    torque : array, [N m], optional; end torque of a free end (default ``boundary.torque``)
    end_rotation : array, [rad], optional; rotation imposed on a clamped end (default
        ``boundary.end_rotation``)
    tol : residual tolerance on the scaled gradient
    path_axis : if given, points along this axis form a path solved in order, each
        warm-started from its neighbour; a change of stability along it is reported as
        ``Status.FOLD``
    gauge_alpha : helix angle of the strain gauge state [rad] (default: the as-made rest)
    fallback : continue failed points from the unloaded rest state (adaptive homotopy)
    rest_helix : optional ``{"alpha_0": [rad], "l_0": [m], "tau_00": [rad/m]}`` arrays that
        replace the scene's as-made helix per point (a design sweep); they broadcast with the
        other inputs
    """
    model = scene if isinstance(scene, Model) else build_model(scene)
    p = _Problem(model)
    sc = model.scene
    _check_load_args(sc, force, strain)
    shape = _input_shape(sc, temperature, force, strain, torque, end_rotation, rest_helix)
    if path_axis is not None:
        if isinstance(path_axis, bool) or not isinstance(path_axis, (int, np.integer)):
            raise ValueError(f"path_axis = {path_axis!r}: expected an integer axis of the inputs")
        if not -len(shape) <= path_axis < len(shape):
            raise ValueError(f"path_axis = {path_axis}: the inputs broadcast to shape {shape}, which has no "
                             f"axis {path_axis} (give array inputs with that axis, or path_axis=None)")
        path_axis = int(path_axis) % len(shape)
    if 0 in shape:
        return _empty_result(shape, sc, tol, p.free)
    shape, batch, load, ga = _prepare(model, temperature, force, strain, torque, end_rotation,
                                      gauge_alpha, rest_helix)
    n = batch.T.shape[0]
    inputs_ok = np.isfinite(batch.T) & np.isfinite(load) & np.isfinite(batch.torque) & np.isfinite(batch.link)
    out_y = np.full((3, n), np.nan)
    inspected = None
    res = np.full(n, np.inf)
    its = np.zeros(n, dtype=np.int64)
    status = np.full(n, Status.NONFINITE_INPUT, dtype=np.int8)

    # Free end, no coupling, normal frame, force control: equilibrium needs K = R l (1 + sin alpha),
    # so K and R of one sign (both zero: the degenerate rest state). Say so instead of iterating.
    impossible = np.zeros(n, dtype=bool)
    if not model.twist_coupled() and p.force_control and not p.clamped and not p.material_frame:
        with np.errstate(invalid="ignore"):  # inf * 0 at non-finite inputs (already status 4)
            same_sign = batch.torque * batch.force > 0
        impossible = inputs_ok & ~(same_sign | ((batch.torque == 0) & (batch.force == 0)))
        status[impossible] = Status.NO_HELICAL_EQUILIBRIUM
    bad_strain = inputs_ok & ~p.force_control & ~np.isfinite(batch.alpha_fix)
    if not p.force_control:
        with np.errstate(invalid="ignore"):
            s = np.sin(ga) * (1.0 + np.where(np.isfinite(load), load, 0.0))
        bad_strain = inputs_ok & ((s <= 0) | (s >= 1))
        status[bad_strain] = Status.INADMISSIBLE
    todo = np.flatnonzero(inputs_ok & ~impossible & ~bad_strain)

    if todo.size:
        b = batch if todo.size == n else batch.take(todo)
        if path_axis is None:
            y, r_, it, conv, finite = _newton(p, b, p.start(b), tol, max_iter)
            st = _classify(p, y, b, conv)
            if fallback:
                retry = np.flatnonzero(st != Status.CONVERGED)
                if retry.size:
                    y2, r2, it2, c2, fold2 = _continuation(p, b.take(retry), tol, max_iter)
                    st2 = _classify(p, y2, b.take(retry), c2)
                    better = st2 == Status.CONVERGED
                    idx = retry[better]
                    y[:, idx], r_[idx] = y2[:, better], r2[better]
                    st[idx] = np.where(fold2[better], Status.FOLD, Status.CONVERGED)
                    it[retry] += it2
            out_y[:, todo], res[todo], its[todo], status[todo] = y, r_, it, st
        else:
            inspected = _solve_path(p, batch, shape, path_axis, todo, tol, max_iter, fallback, out_y, res, its, status)

    conv = (status == Status.CONVERGED) | (status == Status.FOLD)
    if conv.all() and inspected is not None and inspected[3] is not None:
        alpha, l, ti = inspected[0]  # the path kernel's helix variables at each solution
    elif conv.all():
        alpha, l, ti = p.helix(out_y, batch)
    else:
        x = p.helix(np.where(np.isfinite(out_y), out_y, 1.0), batch)
        alpha, l, ti = (np.where(conv, x[i], np.nan) for i in range(3))
    torque_out = np.full(n, np.nan)
    force_out = np.where(p.force_control, batch.force, np.nan)
    min_eig = np.full(n, np.nan)
    stable = np.zeros(n, dtype=bool)
    ci = np.flatnonzero(conv)
    if ci.size:
        bc = batch if ci.size == n else batch.take(ci)
        if inspected is not None and inspected[3] is not None:
            # The path solve inspected every point already (in this order): reuse it.
            if ci.size == n:
                xc, ge, mins = inspected[0], inspected[1], inspected[2]
            else:
                xc, ge, mins = inspected[0][:, ci], inspected[1][:, ci], inspected[2][ci]
        else:
            xc, ge, mins, _ = _inspect(p, out_y[:, ci], bc)
        # End torque: the axial moment -l^2 dU/dl (equal to dU/dtau_i on a clamped normal end).
        if ci.size == n:
            torque_out = -xc[1] ** 2 * ge[1] if p.clamped else bc.torque.copy()
            if not p.force_control:
                force_out = ge[0] / np.cos(xc[0])
            min_eig = mins
            stable = mins > _STABLE_EPS
        else:
            torque_out[ci] = -xc[1] ** 2 * ge[1] if p.clamped else bc.torque
            if not p.force_control:
                force_out[ci] = ge[0] / np.cos(xc[0])
            min_eig[ci] = mins
            stable[ci] = mins > _STABLE_EPS
    if not p.force_control:
        strain_out = np.where(conv, load, np.nan)
    else:
        strain_out = np.sin(alpha) / np.sin(ga) - 1.0  # NaN where alpha is
    if not p.clamped:
        torque_out = np.where(conv, batch.torque, np.nan)

    def sh(a):
        return np.asarray(a).reshape(shape)

    return EquilibriumResult(
        alpha=sh(alpha), l=sh(l), tau_i=sh(ti), torque=sh(torque_out), force=sh(force_out),
        strain=sh(strain_out), temperature=sh(batch.T), converged=sh(conv),
        residual=sh(np.where(conv, res, np.inf)), iterations=sh(its), stable=sh(stable),
        min_eigenvalue=sh(np.where(conv, min_eig, np.nan)), status=sh(status),
        fiber_diameter=sc.material.fiber_diameter, tol=tol, free=p.free,
    )


def _input_shape(sc, temperature, force, strain, torque, end_rotation, rest_helix) -> tuple:
    """The broadcast shape of the inputs, with the argument named when they do not broadcast."""
    named = {"temperature": temperature, "force": force, "strain": strain, "torque": torque,
             "end_rotation": end_rotation, **{f"rest_helix[{k!r}]": v for k, v in (rest_helix or {}).items()}}
    shapes = {k: np.shape(v) for k, v in named.items() if v is not None}
    try:
        return np.broadcast_shapes(*shapes.values())
    except ValueError:
        raise ValueError("the inputs do not broadcast together: "
                         + ", ".join(f"{k} has shape {v}" for k, v in shapes.items())) from None


def _empty_result(shape, sc, tol, free) -> EquilibriumResult:
    """The result of a batch with no points (every array of ``shape``, which has a zero)."""
    f, i, b = np.empty(shape), np.zeros(shape, dtype=np.int64), np.zeros(shape, dtype=bool)
    return EquilibriumResult(alpha=f, l=f.copy(), tau_i=f.copy(), torque=f.copy(), force=f.copy(),
                             strain=f.copy(), temperature=f.copy(), converged=b, residual=f.copy(),
                             iterations=i, stable=b.copy(), min_eigenvalue=f.copy(),
                             status=np.zeros(shape, dtype=np.int8), fiber_diameter=sc.material.fiber_diameter,
                             tol=tol, free=free)


def _solve_path(p, batch, shape, path_axis, todo, tol, max_iter, fallback, out_y, res, its, status):
    """Solve along ``path_axis`` in order, each point warm-started from its predecessor
    (compiled, parallel over paths), then name what happened where the path broke."""
    n = batch.T.shape[0]
    n_steps = shape[path_axis]
    order = np.moveaxis(np.arange(n).reshape(shape), path_axis, -1).reshape(-1, n_steps)
    flat = order.ravel()
    valid = np.zeros(n, dtype=bool)
    valid[todo] = True
    valid = valid[flat]
    identity = bool(np.all(flat == np.arange(n)))
    b = batch if identity else batch.take(flat)
    Y = np.ascontiguousarray(p.start(b))
    r = np.empty(n)
    it = np.empty(n, dtype=np.int64)
    conv = np.empty(n, dtype=np.bool_)
    fin = np.empty(n, dtype=np.bool_)
    X, GE = np.empty((3, n)), np.empty((2, n))
    eig, neg = np.empty(n), np.empty(n, dtype=np.int64)
    p.kernel.newton_paths(Y, *p.matrix(b).args, n_steps, *p.flags, float(tol), int(max_iter), r, it, conv, fin,
                      X, GE, eig, neg)
    conv &= valid
    st = _classify(p, Y, b, conv, X)
    ok = (st == Status.CONVERGED).reshape(-1, n_steps)
    prev_ok = np.zeros_like(ok)
    prev_ok[:, 1:] = ok[:, :-1]
    # A warm start that fails where its predecessor converged: the path reached a limit load
    # (a fold). Walking again from rest would meet the same fold, so say so instead.
    limit = ~ok & prev_ok & valid.reshape(-1, n_steps)
    seen = np.logical_or.accumulate(limit, axis=1)
    st2 = st.reshape(-1, n_steps)
    st2[~ok & seen] = Status.LIMIT_POINT
    # Beyond a limit point a converged point was found from rest: it may be another branch.
    beyond = ok & seen & ~limit
    retry = np.flatnonzero((st != Status.CONVERGED) & (st != Status.LIMIT_POINT) & valid)
    if fallback and retry.size:
        y2, r2, it2, c2, fold2 = _continuation(p, b.take(retry), tol, max_iter)
        st_r = _classify(p, y2, b.take(retry), c2)
        good = st_r == Status.CONVERGED
        ii = retry[good]
        Y[:, ii], r[ii], st[ii] = y2[:, good], r2[good], Status.CONVERGED
        st[ii[fold2[good]]] = Status.FOLD
        it[retry] += it2
        if ii.size:  # the kernel inspected the failed attempt: inspect the new solutions
            X[:, ii], GE[:, ii], eig[ii], neg[ii] = _inspect(p, Y[:, ii], b.take(ii))
    # A change in the number of negative eigenvalues between neighbours: a fold or branch point.
    okc = (st == Status.CONVERGED) | (st == Status.FOLD)
    okc2, neg2 = okc.reshape(-1, n_steps), neg.reshape(-1, n_steps)
    changed = np.zeros_like(okc2)
    changed[:, 1:] = okc2[:, 1:] & okc2[:, :-1] & (neg2[:, 1:] != neg2[:, :-1])
    st2 = st.reshape(-1, n_steps)
    st2[changed | (beyond & okc2)] = Status.FOLD
    if identity and valid.all():
        out_y[:], res[:], its[:], status[:] = Y, r, it, st
        return X, GE, eig, batch
    keep = flat[valid]
    out_y[:, keep], res[keep], its[keep], status[keep] = Y[:, valid], r[valid], it[valid], st[valid]
    inv = np.empty(n, dtype=np.int64)
    inv[flat] = np.arange(n)
    return X[:, inv], GE[:, inv], eig[inv], batch if identity else None
