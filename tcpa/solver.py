"""Equilibria of the uniform helix: a vectorised damped Newton solver with stability and status.

The solver works in scaled coordinates ``y = (alpha, l / l_0, lambda * l_0)`` where
``lambda = tau_i + 1/l`` is the linking rate (end rotation per fibre length). In these
coordinates every boundary condition of MODEL.md section 7 fixes a subset of coordinates:
displacement control fixes ``alpha``, a clamped end fixes ``lambda``; the end-torque work is
linear in ``lambda``. With ``model.bending_frame = "material"`` the internal twist is locked at
``tau_00`` (MODEL.md section 12): the free coordinates are ``alpha`` and ``l`` only, and a
clamped end then also fixes ``l``.

Gradients are divided by the energy scale ``(B + C_tot) / l_0^2``; the residual is the largest
scaled gradient component in the free directions, so it does not depend on the unit system.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from .energy.base import TermContext, strain_map, strains_to_helix
from .energy.terms import AxialForceWork, EndTorqueWork
from .model import Model, RestConstants, build_model, rest_constants
from .scene import Scene

#: Default residual tolerance (scaled gradient). Newton converges quadratically, so the last
#: iteration costs little; see ``tcpa accuracy`` for the measured curve behind this choice.
DEFAULT_TOL = 1e-10
_HALF_PI = 0.5 * math.pi


class Status(IntEnum):
    """Per-point outcome of an equilibrium solve."""

    CONVERGED = 0  #: residual below tolerance, admissible helix
    NO_CONVERGENCE = 1  #: Newton and the continuation fallback both failed
    INADMISSIBLE = 2  #: the only solution found is not a helix with 0 < alpha < pi/2 and l > 0
    NO_HELICAL_EQUILIBRIUM = 3  #: provably none (free end, no coupling, K and R not of one sign)
    NONFINITE_INPUT = 4  #: NaN or inf among the inputs of this point
    FOLD = 5  #: converged, but the path to it passed a fold or branch point (stability changed)
    LIMIT_POINT = 6  #: on a path: no equilibrium near the previous one (the path folded back: a limit load)


STATUS_TEXT = {
    Status.CONVERGED: "converged",
    Status.NO_CONVERGENCE: "no convergence",
    Status.INADMISSIBLE: "no admissible helix (need 0 < alpha < pi/2, l > 0)",
    Status.NO_HELICAL_EQUILIBRIUM: "no helical equilibrium exists (free end without coupling: needs K R > 0)",
    Status.NONFINITE_INPUT: "non-finite input",
    Status.FOLD: "converged past a fold (stability changed along the path)",
    Status.LIMIT_POINT: "past a limit point: the load path folds back before this point (no nearby equilibrium)",
}


@dataclass
class EquilibriumResult:
    """Equilibria at every point, with per-point convergence, stability and status.

    alpha [rad], l [m], tau_i [rad/m], torque [N m] (end torque; the reaction on a clamped end),
    force [N] (the reaction under displacement control), strain [-] from the gauge state,
    temperature [C], residual [-] (scaled gradient), iterations, stable (minimum of the energy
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

    def take(self, idx: np.ndarray) -> "_Batch":
        return _Batch(self.T[idx], self.force[idx], self.torque[idx], self.link[idx],
                      self.alpha_fix[idx], self.rest.take(idx), self.Ls[idx], self.Es[idx])

    def toward(self, t: np.ndarray, model: Model) -> "_Batch":
        """The homotopy from the unloaded rest state (t = 0) to this batch (t = 1)."""
        r, T_ref = self.rest, model.scene.material.T_ref
        return _Batch(T_ref + t * (self.T - T_ref), t * self.force, t * self.torque,
                      r.link_0 + t * (self.link - r.link_0),
                      r.alpha_0 + t * (self.alpha_fix - r.alpha_0), r, self.Ls, self.Es)


class _Problem:
    """Scaled derivatives of the potential for one model and boundary condition."""

    def __init__(self, model: Model):
        self.model = model
        sc = model.scene
        self.material_frame = sc.model.bending_frame == "material"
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
        self.work_terms = []
        if self.force_control:
            self.work_terms.append(AxialForceWork())
        if not self.clamped:
            self.work_terms.append(EndTorqueWork())

    # -- coordinates ---------------------------------------------------------------------
    def helix(self, y: np.ndarray, b: _Batch) -> np.ndarray:
        """Helix variables x = (alpha, l, tau_i) of scaled coordinates y."""
        l = b.Ls * y[1]
        if self.material_frame:
            ti = b.rest.tau_00 * np.ones_like(l)
        else:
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

    def fix(self, y: np.ndarray, b: _Batch) -> np.ndarray:
        """Impose the fixed coordinates of the boundary condition on y (in place)."""
        if not self.force_control:
            y[0] = b.alpha_fix
        if self.clamped:
            y[2] = b.link * b.Ls
            if self.material_frame:
                y[1] = 1.0 / ((b.link - b.rest.tau_00) * b.Ls)
        return y

    # -- derivatives -----------------------------------------------------------------------
    def context(self, b: _Batch) -> TermContext:
        m = self.model
        return TermContext(rig=m.rigidities(b.T), rest=b.rest, coupling=m.scene.coupling,
                           force=b.force, torque=b.torque)

    def elastic(self, x: np.ndarray, ctx: TermContext):
        """Elastic energy's gradient and Hessian in x: the sum of the scene's terms only."""
        q, J, k2, t2 = strain_map(x)
        gq = np.zeros_like(q)
        hq = np.zeros((3,) + q.shape)
        for term in self.model.terms:
            _, g, h = term.in_strains(q, ctx)
            gq += g
            hq += h
        return strains_to_helix(gq, hq, J, k2, t2)

    def derivatives(self, y: np.ndarray, b: _Batch):
        """Scaled gradient (3, n) and Hessian (3, 3, n) in y, and the elastic gradient in x."""
        x = self.helix(y, b)
        ctx = self.context(b)
        ge, He = self.elastic(x, ctx)
        g, H = ge.copy(), He.copy()
        for term in self.work_terms:
            _, gw, hw = term.evaluate(x, ctx)
            g += gw
            H += hw
        Ls, u = b.Ls, y[1]
        n = y.shape[1]
        Jy = np.zeros((3, 3, n))
        Jy[0, 0] = 1.0
        Jy[1, 1] = Ls
        if not self.material_frame:
            Jy[2, 1] = 1.0 / (Ls * u * u)
            Jy[2, 2] = 1.0 / Ls
        gy = np.einsum("i...,ij...->j...", g, Jy)
        Hy = np.einsum("ia...,ij...,jb...->ab...", Jy, H, Jy)
        if not self.material_frame:
            Hy[1, 1] += g[2] * (-2.0 / (Ls * u * u * u))
        return gy / b.Es, Hy / b.Es, x, ge


def _free_parts(self_free, g, H):
    f = list(self_free)
    gf = g[f]
    Hf = H[np.ix_(f, f)]
    return gf, Hf


def _newton(p: _Problem, b: _Batch, y: np.ndarray, tol: float, max_iter: int):
    """Damped Newton on the free coordinates of every point at once.

    Returns (y, residual, iterations, converged, finite).
    """
    n = y.shape[1]
    free = list(p.free)
    res = np.full(n, np.inf)
    it = np.zeros(n, dtype=np.int64)
    conv = np.zeros(n, dtype=bool)
    finite = np.ones(n, dtype=bool)
    y = p.fix(y.copy(), b)
    if not free:
        g, H, x, _ = p.derivatives(y, b)
        res[:] = 0.0
        conv[:] = np.all(np.isfinite(x), axis=0)
        return y, res, it, conv, conv.copy()
    act = np.arange(n)
    stall = np.zeros(n, dtype=np.int64)
    g, H, _, _ = p.derivatives(y, b)
    gf, Hf = _free_parts(free, g, H)
    for k in range(max_iter + 1):
        r = np.max(np.abs(gf), axis=0)
        fin = np.isfinite(r) & np.all(np.isfinite(Hf), axis=(0, 1))
        res[act] = np.where(fin, r, np.inf)
        finite[act[~fin]] = False
        done = (r < tol) & fin
        conv[act[done]] = True
        # A point whose line search found no decrease three times running has stalled (no
        # solution near): stop iterating it rather than spend the whole budget.
        keep = fin & ~done & (stall[act] < 3)
        if k == max_iter or not keep.any():
            break
        act, gf, Hf = act[keep], gf[:, keep], Hf[:, :, keep]
        ya, ba = y[:, act], b.take(act)
        # Newton step; a singular Jacobian gets a tiny Levenberg shift rather than a crash.
        A = np.moveaxis(Hf, -1, 0)
        rhs = -gf.T[..., None]
        try:
            step = np.linalg.solve(A, rhs)[..., 0].T
        except np.linalg.LinAlgError:
            shift = 1e-12 * (1.0 + np.abs(A).max(axis=(1, 2)))[:, None, None] * np.eye(len(free))
            step = np.linalg.solve(A + shift, rhs)[..., 0].T
        full = np.zeros_like(ya)
        full[free] = step
        # Keep the step inside the domain: |d alpha| <= 0.3, l stays positive, alpha in (-pi/2, pi/2).
        s = np.ones(act.size)
        da, du, dw = full[0], full[1], full[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.minimum(s, np.where(np.abs(da) > 0.3, 0.3 / np.abs(da), 1.0))
            s = np.minimum(s, np.where(du < -0.5 * ya[1], -0.5 * ya[1] / du, 1.0))
            s = np.minimum(s, np.where(np.abs(dw) > 0.5 * (np.abs(ya[2]) + 0.1),
                                       0.5 * (np.abs(ya[2]) + 0.1) / np.abs(dw), 1.0))
            room = np.where(da > 0, _HALF_PI - ya[0], ya[0] + _HALF_PI)
            s = np.minimum(s, np.where(np.abs(da) * s > 0.9 * room, 0.9 * room / np.abs(da), 1.0))
        s = np.where(np.isfinite(s), s, 0.0)
        # Backtracking on the residual norm (saddles are equilibria too: no energy descent).
        r0 = np.sqrt(np.sum(gf * gf, axis=0))
        t = s.copy()
        ynew = ya + t * full
        g2, H2, _, _ = p.derivatives(ynew, ba)
        gf2, Hf2 = _free_parts(free, g2, H2)
        for _ in range(6):
            r2 = np.sqrt(np.sum(gf2 * gf2, axis=0))
            bad = ~(r2 <= (1.0 - 1e-4 * t) * r0)
            if not bad.any():
                break
            t[bad] *= 0.5
            yb = ya[:, bad] + t[bad] * full[:, bad]
            gb, Hb, _, _ = p.derivatives(yb, ba.take(np.flatnonzero(bad)))
            ynew[:, bad] = yb
            gfb, Hfb = _free_parts(free, gb, Hb)
            gf2[:, bad], Hf2[:, :, bad] = gfb, Hfb
        r2 = np.sqrt(np.sum(gf2 * gf2, axis=0))
        stall[act] = np.where(r2 < r0, 0, stall[act] + 1)
        y[:, act] = ynew
        gf, Hf = gf2, Hf2
        it[act] += 1
    return y, res, it, conv, finite


def _stability(p: _Problem, y: np.ndarray, b: _Batch):
    """Smallest eigenvalue of the scaled Hessian in the free directions, and its sign count."""
    n = y.shape[1]
    if not p.free or n == 0:
        return np.full(n, np.inf), np.zeros(n, dtype=np.int64)
    _, H, _, _ = p.derivatives(y, b)
    _, Hf = _free_parts(p.free, np.zeros((3, n)), H)
    A = np.moveaxis(Hf, -1, 0)
    ok = np.all(np.isfinite(A), axis=(1, 2))
    ev = np.full((n, len(p.free)), np.nan)
    if ok.any():
        ev[ok] = np.linalg.eigvalsh(A[ok])
    mins = np.where(ok, ev[:, 0] if ev.size else np.inf, -np.inf)
    neg = np.sum(ev < 0, axis=1)
    return mins, neg


_STRAIGHT = 1e-4  # [rad] margin below pi/2 where a helix counts as straightened
_STABLE_EPS = 1e-9  # scaled eigenvalues are O(1); a zero mode shows as ~1e-16


def _classify(p: _Problem, y, b: _Batch, conv):
    x = p.helix(y, b)
    # Within 1e-4 rad of pi/2 the coil has straightened: every equation carries a factor
    # cos(alpha), so a small residual there no longer certifies a helical equilibrium.
    admissible = (x[0] > 0) & (x[0] < _HALF_PI - _STRAIGHT) & (x[1] > 0) & np.all(np.isfinite(x), axis=0)
    status = np.full(y.shape[1], Status.NO_CONVERGENCE, dtype=np.int8)
    status[conv & admissible] = Status.CONVERGED
    status[conv & ~admissible] = Status.INADMISSIBLE
    # Not converged but pushed out of the domain (alpha -> 0 or pi/2, l -> 0): no admissible helix.
    edge = ~conv & ((x[0] <= 1e-6) | (x[0] >= _HALF_PI - _STRAIGHT) | ~np.isfinite(x[1]))
    status[edge] = Status.INADMISSIBLE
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


def _prepare(model: Model, temperature, force, strain, torque, end_rotation, gauge_alpha,
             rest_helix=None):
    sc = model.scene
    force_control = sc.boundary.axial == "force"
    if force_control and (force is None or strain is not None):
        raise ValueError("boundary.axial = 'force': give force= (not strain=)")
    if not force_control and (strain is None or force is not None):
        raise ValueError("boundary.axial = 'displacement': give strain= (not force=)")
    torque = sc.boundary.torque if torque is None else torque
    end_rotation = sc.boundary.end_rotation if end_rotation is None else end_rotation
    load = force if force_control else strain
    geo = dict(rest_helix or {})
    extra = [geo.get(k) for k in ("alpha_0", "l_0", "tau_00")]
    given = [v for v in extra if v is not None]
    arrs = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (temperature, load, torque, end_rotation, *given)))
    shape = arrs[0].shape
    T, load, K, rot = (a.ravel().copy() for a in arrs[:4])
    it = iter(a.ravel().copy() for a in arrs[4:])
    extra = [None if v is None else next(it) for v in extra]
    if given:
        r = rest_constants(sc, *extra).broadcast(T.size)
    else:
        r = model.rest.broadcast(T.size)
    ga = r.alpha_0 if gauge_alpha is None else np.full(T.size, float(gauge_alpha))
    link = r.link_0 + rot / sc.geometry.fiber_length
    if force_control:
        R, alpha_fix = load, np.full(T.shape, r.alpha_0)
    else:
        R = np.zeros_like(T)
        with np.errstate(invalid="ignore"):
            alpha_fix = np.arcsin(np.clip(np.sin(ga) * (1.0 + load), -1, 1))
    if sc.boundary.torsion == "clamped":
        K = np.zeros_like(T)
    m = sc.material
    Es = (m.bending_rigidity + m.torsional_rigidity) / r.l_0**2
    return shape, _Batch(T, R, K, link, alpha_fix, r, r.l_0.copy(), Es), load, ga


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
    shape, batch, load, ga = _prepare(model, temperature, force, strain, torque, end_rotation,
                                      gauge_alpha, rest_helix)
    n = batch.T.shape[0]
    inputs_ok = np.isfinite(batch.T) & np.isfinite(load) & np.isfinite(batch.torque) & np.isfinite(batch.link)
    out_y = np.full((3, n), np.nan)
    res = np.full(n, np.inf)
    its = np.zeros(n, dtype=np.int64)
    status = np.full(n, Status.NONFINITE_INPUT, dtype=np.int8)

    # Free end, no coupling, normal frame, force control: equilibrium needs K = R l (1 + sin alpha),
    # so K and R of one sign (both zero: the degenerate rest state). Say so instead of iterating.
    impossible = np.zeros(n, dtype=bool)
    no_coupling = sc.model.coupling == 0 or (sc.coupling.B_C1 == 0 and (sc.model.coupling == 1 or sc.coupling.B_C2 == 0))
    if no_coupling and p.force_control and not p.clamped and not p.material_frame:
        impossible = inputs_ok & ~((batch.torque * batch.force > 0) | ((batch.torque == 0) & (batch.force == 0)))
        status[impossible] = Status.NO_HELICAL_EQUILIBRIUM
    bad_strain = inputs_ok & ~p.force_control & ~np.isfinite(batch.alpha_fix)
    if not p.force_control:
        with np.errstate(invalid="ignore"):
            s = np.sin(ga) * (1.0 + np.where(np.isfinite(load), load, 0.0))
        bad_strain = inputs_ok & ((s <= 0) | (s >= 1))
        status[bad_strain] = Status.INADMISSIBLE
    todo = np.flatnonzero(inputs_ok & ~impossible & ~bad_strain)

    if todo.size:
        b = batch.take(todo)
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
            _solve_path(p, batch, shape, path_axis, todo, tol, max_iter, fallback, out_y, res, its, status)

    x = p.helix(np.where(np.isfinite(out_y), out_y, 1.0), batch)
    conv = (status == Status.CONVERGED) | (status == Status.FOLD)
    alpha, l, ti = (np.where(conv, x[i], np.nan) for i in range(3))
    torque_out = np.full(n, np.nan)
    force_out = np.where(p.force_control, batch.force, np.nan)
    min_eig = np.full(n, np.nan)
    stable = np.zeros(n, dtype=bool)
    ci = np.flatnonzero(conv)
    if ci.size:
        bc = batch.take(ci)
        yc = out_y[:, ci]
        _, _, xc, ge = p.derivatives(yc, bc)
        # End torque: the axial moment -l^2 dU/dl (equal to dU/dtau_i on a clamped normal end).
        torque_out[ci] = -xc[1] ** 2 * ge[1] if p.clamped else bc.torque
        if not p.force_control:
            force_out[ci] = ge[0] / np.cos(xc[0])
        mins, _ = _stability(p, yc, bc)
        min_eig[ci] = mins
        stable[ci] = mins > _STABLE_EPS
    strain_out = np.where(conv, np.sin(alpha) / np.sin(ga) - 1.0, np.nan)
    if not p.force_control:
        strain_out = np.where(conv, load, np.nan)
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


def _solve_path(p, batch, shape, path_axis, todo, tol, max_iter, fallback, out_y, res, its, status):
    """Solve along ``path_axis`` in order, warm-starting each point from its predecessor."""
    n = batch.T.shape[0]
    grid = np.arange(n).reshape(shape)
    grid = np.moveaxis(grid, path_axis, -1).reshape(-1, shape[path_axis])
    valid = np.zeros(n, dtype=bool)
    valid[todo] = True
    prev_y = None
    prev_neg = None
    prev_ok = None
    limit = None
    for j in range(grid.shape[1]):
        idx = grid[:, j]
        sel = valid[idx]
        cols = idx[sel]
        if cols.size == 0:
            prev_y = None
            continue
        b = batch.take(cols)
        y0 = p.start(b)
        warm = np.zeros(cols.size, dtype=bool)
        if prev_y is not None:
            py = prev_y[:, sel]
            use = prev_ok[sel]
            y0[:, use] = py[:, use]
            warm = use
        y, r_, it, conv, finite = _newton(p, b, y0, tol, max_iter)
        st = _classify(p, y, b, conv)
        jumped = np.zeros(cols.size, dtype=bool)
        # A warm start that fails where its predecessor converged: the path reached a limit
        # load (fold). Walking again from rest would meet the same fold, so say so instead.
        lane_limit = limit[sel] if limit is not None else np.zeros(cols.size, dtype=bool)
        at_limit = (warm | lane_limit) & (st != Status.CONVERGED)
        st[at_limit] = Status.LIMIT_POINT
        if fallback:
            retry = np.flatnonzero((st != Status.CONVERGED) & ~at_limit)
            if retry.size:
                y2, r2, it2, c2, fold2 = _continuation(p, b.take(retry), tol, max_iter)
                st2 = _classify(p, y2, b.take(retry), c2)
                better = st2 == Status.CONVERGED
                ii = retry[better]
                y[:, ii], r_[ii], st[ii] = y2[:, better], r2[better], Status.CONVERGED
                it[retry] += it2
                # A warm start that failed where the previous point converged: the path left
                # its branch here (a fold); the point found from rest may be on another branch.
                jumped[ii] = warm[ii]
        okm = st == Status.CONVERGED
        mins, neg = _stability(p, np.where(okm, y, p.start(b)), b)
        if prev_neg is not None:
            changed = okm & warm & (neg != prev_neg[sel])
            st[changed | (jumped & okm)] = Status.FOLD
        out_y[:, cols], res[cols], its[cols], status[cols] = y, r_, it, st
        py_full = np.full((3, idx.size), np.nan)
        py_full[:, sel] = y
        ok_full = np.zeros(idx.size, dtype=bool)
        ok_full[sel] = okm | (st == Status.FOLD)
        neg_full = np.zeros(idx.size, dtype=np.int64)
        neg_full[sel] = neg
        lim_full = np.zeros(idx.size, dtype=bool) if limit is None else limit.copy()
        lim_full[sel] = st == Status.LIMIT_POINT
        prev_y, prev_ok, prev_neg, limit = py_full, ok_full, neg_full, lim_full
