"""Equilibria of the uniform helix: a vectorised damped Newton solver with stability and status.

The solver works in scaled coordinates ``y = (alpha, l / l_0, lambda * l_0)`` where
``lambda = tau_i + 1/l`` is the linking rate (end rotation per fibre length). In these
coordinates every boundary condition of MODEL.md section 7 fixes a subset of coordinates:
displacement control fixes ``alpha``, a clamped end fixes ``lambda``; the end-torque work is
linear in ``lambda``. With ``model.bending_frame = "material"`` the internal twist is locked at
``tau_00`` (MODEL.md section 12): the free coordinates are ``alpha`` and ``l`` only, and a
clamped end then also fixes ``l``.

Newton steps use the gradient divided by the energy scale ``(B + C_tot) / l_0^2`` (the sum of
the scene's rigidities in N m^2 over l_0^2). Convergence is judged on the balance equations of
MODEL.md section 3 at the returned helix, each on its own terms: every free equation [N m] over
the sum of the magnitudes of its terms plus the elastic moment scale ``(B + C_tot)/l_0``; the
residual is the largest of them. A point whose iterate runs off to ``l > 100 l_0`` or to
``alpha -> pi/2`` without meeting that test has run off toward the straight rod:
:attr:`Status.STRAIGHTENED` (no helix found).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tcpa.solver import labelled
from tcpa.physics.effects.base import Quantities, TermContext, row_value
from tcpa.physics.model import Model, build_model, rest_constants
from tcpa.solver.params import GridParams, Params, pack, pack_grid
from tcpa.scene.tables import Scene
from tcpa.solver.status import N_STATUS, STATUS_TEXT, Status

#: Default tolerance on the largest balance equation over its moment scale. Newton converges
#: quadratically, so the last iteration costs little; ``tcpa accuracy`` measures the curve
#: behind this choice.
DEFAULT_TOL = 1e-10


@dataclass
class EquilibriumResult:
    """Equilibria at every point, with per-point convergence, stability and status.

    alpha [rad], l [m], tau_i [rad/m], torque [N m] (end torque; the reaction on a clamped end),
    force [N] (the reaction under displacement control), strain [-] from the gauge state,
    temperature [C], residual [-] (largest balance equation over the magnitudes of its own terms
    plus the elastic moment scale), iterations,
    stable (minimum of the energy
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
    fiber_area: float = float("nan")
    tol: float = DEFAULT_TOL
    free: tuple[int, ...] = field(default=())
    #: Names of the dimensions (after the inputs that vary along them) and their coordinates.
    dims: tuple[str, ...] = field(default=())
    coords: dict = field(default_factory=dict)

    @property
    def statuses(self) -> np.ndarray:
        """The status of every point as :class:`Status` members (an object array)."""
        return np.vectorize(Status, otypes=[object])(self.status)

    def to_xarray(self):
        """An ``xarray.Dataset`` with named dimensions, coordinates, units and CF status flags."""
        return labelled.to_xarray(self)

    def to_dataframe(self):
        """A tidy ``pandas.DataFrame``: one row per point."""
        return labelled.to_dataframe(self)

    @property
    def ok(self) -> np.ndarray:
        """Points with a usable equilibrium (converged, possibly past a fold)."""
        return self.converged

    @property
    def stress(self) -> np.ndarray:
        """Axial force over the fibre cross-section [Pa]."""
        return self.force / self.fiber_area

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
    rest: Quantities  # one rest state per point (1-D arrays)
    Ls: np.ndarray  # length scale l_0 [m]
    Es: np.ndarray  # energy scale (B + C_tot) / l_0^2 [J/m]
    P: "Params | None" = None  # the kernel's parameters, once built

    def take(self, idx: np.ndarray) -> "_Batch":
        return _Batch(
            self.T[idx],
            self.force[idx],
            self.torque[idx],
            self.link[idx],
            self.alpha_fix[idx],
            self.rest.take(idx),
            self.Ls[idx],
            self.Es[idx],
            None if self.P is None else self.P.take(idx),
        )

    def toward(self, t: np.ndarray, model: Model) -> "_Batch":
        """The homotopy from the unloaded rest state (t = 0) to this batch (t = 1)."""
        r, T_ref = self.rest, model.scene.material.T_ref
        return _Batch(
            T_ref + t * (self.T - T_ref),
            t * self.force,
            t * self.torque,
            r.link_0 + t * (self.link - r.link_0),
            r.alpha_0 + t * (self.alpha_fix - r.alpha_0),
            r,
            self.Ls,
            self.Es,
        )


class _Problem:
    """Coordinates of one model and boundary condition; derivatives come from the model's
    compiled kernel (:mod:`tcpa.solver.kernel.build`), which holds every registered effect; the bits of this
    model's effects select what it evaluates."""

    def __init__(self, model: Model):
        self.model = model
        sc = model.scene
        self.kernel = model.kernel
        self.material_frame = model.locks_internal_twist
        self.force_control = sc.boundary.axial == "force"
        self.clamped = sc.boundary.torsion == "clamped"
        # Run-time arguments of the kernel: the boundary conditions and the bits of the effects.
        self.mask = model.kernel_mask
        self.flags = (self.force_control, self.clamped, self.mask)
        # The free coordinates, as the kernel chooses them (one rule, compiled).
        free, nf = self.kernel.module._free_set(*self.flags)
        self.free = tuple(int(f) for f in free[:nf])
        self.readers = {r: e for e in model.strain_effects for r in e.rows}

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
        return pack(
            self.kernel.layout.names, self.row_values(b.T, b.rest, b.force, b.torque, b.link, b.alpha_fix, b.Ls, b.Es)
        )

    def row_values(self, T, rest, force, torque, link, alpha_fix, Ls, Es) -> dict:
        """Every row of the kernel's layout at the points: the core rows from the loads and the
        as-made helix; the others from the model (rigidities and rest constants at ``T``, the
        effects' scene constants). Rows only effects that are off read are NaN: never read."""
        model = self.model
        with np.errstate(invalid="ignore", over="ignore"):  # non-finite inputs: their points are flagged
            ctx = TermContext(
                rig=model.rigidities(T),
                rest=model.rest_at(rest, T),
                scene=model.scene,
                force=force,
                torque=torque,
                temperature=T,
            )
        core = {
            "A0": rest.alpha_0,
            "L0": rest.l_0,
            "T00": rest.tau_00,
            "LINK0": rest.link_0,
            "R": force,
            "K": torque,
            "LINK": link,
            "AFIX": alpha_fix,
            "LS": Ls,
            "ES": Es,
        }
        return {
            n: core[n] if n in core else (row_value(n, ctx, self.readers[n]) if n in self.readers else np.nan)
            for n in self.kernel.layout.names
        }

    def derivatives(self, y: np.ndarray, b: _Batch):
        """Scaled gradient (3, n) and Hessian (3, 3, n) in y, the helix x, and dU/d(alpha, l)."""
        W = self.kernel.derivatives(np.ascontiguousarray(y, dtype=float), *self.matrix(b).args, *self.flags)
        g = W[0:3]
        H = np.empty((3, 3, y.shape[1]))
        for (i, j), k in {(0, 0): 3, (1, 1): 4, (2, 2): 5, (0, 1): 6, (0, 2): 7, (1, 2): 8}.items():
            H[i, j] = H[j, i] = W[k]
        return g, H, W[9:12], W[12:14]


@dataclass
class _Out:
    """The kernel's per-point outputs (see ``solve`` in :mod:`tcpa._kernel_body`)."""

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

    @classmethod
    def empty(cls, n: int, with_y: bool) -> "_Out":
        f = lambda: np.empty(n)  # noqa: E731
        return cls(
            np.empty((3, n if with_y else 0)),
            f(),
            f(),
            f(),
            f(),
            f(),
            f(),
            f(),
            np.empty(n, dtype=np.int64),
            np.empty(n, dtype=np.int8),
            f(),
            np.empty(n, dtype=np.int8),
            np.empty(n, dtype=np.bool_),
        )

    @property
    def arrays(self) -> tuple:
        return (
            self.Y,
            self.alpha,
            self.l,
            self.tau_i,
            self.torque,
            self.force,
            self.strain,
            self.residual,
            self.iterations,
            self.status,
            self.min_eig,
            self.neg,
            self.stable,
            self.counts,
        )

    def status_counts(self) -> np.ndarray:
        """Points per status code (0-7), as the kernel counted them (kept up to date by put)."""
        return self.counts.sum(axis=0)

    def put(self, idx: np.ndarray, other: "_Out", sel=slice(None)) -> None:
        """Copy ``other``'s points ``sel`` into this one's points ``idx``."""
        old = np.bincount(self.status[idx], minlength=N_STATUS)
        for f in ("alpha", "l", "tau_i", "torque", "force", "strain", "residual", "status", "min_eig", "neg", "stable"):
            getattr(self, f)[idx] = getattr(other, f)[sel]
        self.recount(old, idx)

    def recount(self, old: np.ndarray, idx: np.ndarray) -> None:
        """Update the counts after the statuses of points ``idx`` (``old``: their former counts)
        changed."""
        self.counts[0] += np.bincount(self.status[idx], minlength=N_STATUS) - old


_NO_PRE = np.empty(0, dtype=np.int8)


def _run(
    p: _Problem,
    P: "GridParams",
    n: int,
    n_steps: int,
    warm: bool,
    tol: float,
    max_iter: int,
    y: np.ndarray | None = None,
    pre: np.ndarray | None = None,
    gauge_alpha: float = math.nan,
    stop: int = 0,
) -> _Out:
    """Call the compiled ``solve`` on n points in groups of ``n_steps`` (see its docstring)."""
    out = _Out.empty(n, y is not None)
    if y is not None:
        out.Y[:] = y
    if n:
        p.kernel.solve(
            int(n_steps),
            bool(warm),
            y is not None,
            *P.args,
            _NO_PRE if pre is None else pre,
            float(gauge_alpha),
            *p.flags,
            float(tol),
            int(max_iter),
            int(stop),
            *out.arrays,
        )
    return out


def _solve_flat(p: _Problem, b: _Batch, y: np.ndarray, tol: float, max_iter: int, gauge_alpha=math.nan) -> _Out:
    """Damped Newton from ``y`` at every point of the flat batch ``b`` (no warm start)."""
    return _run(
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


def _stability(p: _Problem, y: np.ndarray, b: _Batch):
    """Smallest scaled Hessian eigenvalue and negative count at y (no iteration)."""
    o = _solve_flat(p, b, y, 0.0, 0)
    return o.min_eig, o.neg


def _continuation(p: _Problem, b: _Batch, tol: float, max_iter: int, max_steps: int = 40, dt_min: float = 5e-3):
    """Adaptive homotopy from the unloaded rest state to each point (the fallback path).

    Returns (y, iterations, converged, fold) where ``fold`` flags a change of the number of
    negative Hessian eigenvalues along the way (a fold or branch point was passed).
    """
    n = b.T.shape[0]
    t = np.zeros(n)
    dt = np.full(n, 0.125)
    b0 = b.toward(t, p.model)
    y = p.start(b0)
    its = np.zeros(n, dtype=np.int64)
    failed = np.zeros(n, dtype=bool)
    fold = np.zeros(n, dtype=bool)
    _, neg_prev = _stability(p, y, b0)
    for _ in range(max_steps):
        act = np.flatnonzero((t < 1.0) & ~failed)
        if act.size == 0:
            break
        tt = np.minimum(t[act] + dt[act], 1.0)
        bt = (b if act.size == n else b.take(act)).toward(tt, p.model)
        o = _solve_flat(p, bt, y if act.size == n else y[:, act], tol, min(max_iter, 15))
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


def _controlled(model: Model, force, strain) -> Model:
    """The model under the axial control the keyword asks for: ``force=`` (force control) or
    ``strain=`` (displacement control); the scene's torsional condition is kept."""
    if (force is None) == (strain is None):
        raise ValueError("give exactly one of force= [N] (force control) or strain= [-] (displacement control)")
    axial = "force" if force is not None else "displacement"
    if model.scene.boundary.axial == axial:
        return model
    return build_model(model.scene.with_values({"boundary.axial": axial}))


@dataclass
class _Grid:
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

    def batch(self, idx: np.ndarray | None = None) -> _Batch:
        """The flat batch of the points ``idx`` (all when None)."""
        idx = np.arange(self.n) if idx is None else np.asarray(idx)
        gs = np.divmod(idx, self.S)
        r = Quantities({k: self.at(v, idx, gs) for k, v in self.rest.items()})
        return _Batch(
            *(self.at(getattr(self, f), idx, gs) for f in ("T", "force", "torque", "link", "alpha_fix")),
            r,
            self.at(self.Ls, idx, gs),
            self.at(self.Es, idx, gs),
        )

    def to_output(self, a: np.ndarray) -> np.ndarray:
        """A flat per-point array in group-major order, back in the inputs' shape."""
        if not self.shape:
            return a.reshape(())
        moved = tuple(np.delete(np.array(self.shape), self.axis)) + (self.shape[self.axis],)
        a = a.reshape(moved)
        if self.axis == len(self.shape) - 1:
            return a
        return np.ascontiguousarray(np.moveaxis(a, -1, self.axis))


def _prepare_grid(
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
) -> _Grid:
    """The batch of the broadcast inputs as a :class:`_Grid` with step axis ``axis`` (default:
    the last)."""
    sc = model.scene
    force_control = sc.boundary.axial == "force"
    nd = len(shape)
    ax = (nd - 1 if axis is None else axis) if nd else -1
    G = int(np.prod([k for i, k in enumerate(shape) if i != ax])) if nd else 1
    S = shape[ax] if nd else 1

    def grid(v):
        a = np.asarray(v, dtype=float)
        if not nd:
            return a.reshape(1, 1)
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
    extra = [None if geo.get(k) is None else grid(geo[k]) for k in ("alpha_0", "l_0", "tau_00")]
    r = rest_constants(sc, *extra, effects=model.effects) if any(v is not None for v in extra) else model.rest
    r = Quantities({k: np.asarray(v, dtype=float) for k, v in r.items()})
    ga = r.alpha_0 if gauge_alpha is None else float(gauge_alpha)
    link = r.link_0 + rot / sc.geometry.fiber_length
    if force_control:
        R, alpha_fix = load, r.alpha_0
    else:
        R = np.zeros((1, 1))  # no axial load under displacement control
        with np.errstate(invalid="ignore"):
            alpha_fix = np.arcsin(np.clip(np.sin(ga) * (1.0 + load), -1, 1))
    if sc.boundary.torsion == "clamped":
        K = np.zeros((1, 1))  # the torque is a reaction there, not a load
    Es = model.energy_scale(r.l_0)
    return _Grid(shape, ax, G, S, T, load, R, K, link, alpha_fix, r, r.l_0, Es)


def _prepare(model: Model, temperature, force, strain, torque, end_rotation, gauge_alpha, rest_helix=None):
    """(shape, flat batch of every point, load, gauge alpha) of the broadcast inputs."""
    shape = _input_shape(model.scene, temperature, force, strain, torque, end_rotation, rest_helix)
    g = _prepare_grid(model, temperature, force, strain, torque, end_rotation, gauge_alpha, rest_helix, shape, None)
    b = g.batch()
    ga = b.rest.alpha_0 if gauge_alpha is None else np.full(g.n, float(gauge_alpha))
    return shape, b, g.full(g.load), ga


def _pre_status(model: Model, p: _Problem, g: _Grid, gauge_alpha) -> np.ndarray | None:
    """Statuses decided before the solve (int8 per point, -1 where the point is to be solved),
    or None when every point is to be solved (checked on the grid's own, smaller arrays)."""
    fin = [np.isfinite(a) for a in (g.T, g.load, g.torque, g.link)]
    # Free end, no coupling, normal frame, force control: equilibrium needs K = R l (1 + sin alpha),
    # so K and R of one sign (both zero: the degenerate rest state). Say so instead of iterating.
    sign_check = not model.twist_coupled() and p.force_control and not p.clamped and not p.material_frame
    if sign_check:
        with np.errstate(invalid="ignore"):
            impossible = ~((g.torque * g.force > 0) | ((g.torque == 0) & (g.force == 0)))
    else:
        impossible = np.zeros((1, 1), dtype=bool)
    if not p.force_control:
        ga = g.rest.alpha_0 if gauge_alpha is None else float(gauge_alpha)
        with np.errstate(invalid="ignore"):
            s = np.sin(ga) * (1.0 + np.where(np.isfinite(g.load), g.load, 0.0))
        bad_strain = (s <= 0) | (s >= 1)
    else:
        bad_strain = np.zeros((1, 1), dtype=bool)
    with np.errstate(invalid="ignore"):
        outside = model.outside_range(np.where(fin[0], g.T, model.scene.material.T_ref))
    if all(f.all() for f in fin) and not impossible.any() and not bad_strain.any() and not outside.any():
        return None
    ok = np.broadcast_to(fin[0] & fin[1] & fin[2] & fin[3], (g.G, g.S))
    pre = np.full((g.G, g.S), Status.NONFINITE_INPUT, dtype=np.int8)
    pre[ok] = -1
    pre[ok & np.broadcast_to(outside, (g.G, g.S))] = Status.OUTSIDE_RANGE
    pre[ok & np.broadcast_to(impossible, (g.G, g.S)) & (pre == -1)] = Status.NO_HELICAL_EQUILIBRIUM
    pre[ok & np.broadcast_to(bad_strain, (g.G, g.S)) & (pre == -1)] = Status.INADMISSIBLE
    return pre.ravel()


def _pack_grid(p: _Problem, g: _Grid) -> GridParams:
    """The kernel's parameters of a grid: rows per group, per step or per point, as they vary."""
    values = p.row_values(g.T, g.rest, g.force, g.torque, g.link, g.alpha_fix, g.Ls, g.Es)
    return pack_grid(p.kernel.layout.names, values, g.G, g.S)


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
) -> EquilibriumResult:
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
    tol : tolerance on the largest balance equation over its moment scale [-]
    path_axis : if given, points along this axis form a path solved in order, each
        warm-started from its neighbour; a change of stability along it is reported as
        ``Status.FOLD``
    gauge_alpha : helix angle of the strain gauge state [rad] (default: the as-made rest)
    fallback : continue failed points from the unloaded rest state (adaptive homotopy)
    rest_helix : optional ``{"alpha_0": [rad], "l_0": [m], "tau_00": [rad/m]}`` arrays that
        replace the scene's as-made helix per point (a design sweep); they broadcast with the
        other inputs
    path_stop : on paths, leave points unsolved past each path's first limit point
        (``"limit"``: they are marked ``LIMIT_POINT``, for a caller that solves them again on
        their own) or past its first point not plainly converged (``"failure"``: marked
        ``NO_CONVERGENCE``, for a bound from the converged start of each path)
    """
    stop = _PATH_STOP.get(path_stop)
    if stop is None or (stop and path_axis is None):
        raise ValueError(
            f"path_stop = {path_stop!r}: expected None, 'limit' or 'failure', the last two with a path_axis"
        )
    model = _controlled(scene if isinstance(scene, Model) else build_model(scene), force, strain)
    p = _Problem(model)
    sc = model.scene
    shape = _input_shape(sc, temperature, force, strain, torque, end_rotation, rest_helix)
    named = {
        "temperature": temperature,
        "force": force,
        "strain": strain,
        "torque": torque,
        "end_rotation": end_rotation,
        **(rest_helix or {}),
    }
    dims, coords = labelled.name_dimensions(named, shape)
    path_axis = _path_axis(
        dims.index(path_axis) if isinstance(path_axis, str) and path_axis in dims else path_axis, shape, dims
    )
    if 0 in shape:
        return _empty_result(shape, sc, tol, p.free)
    g = _prepare_grid(
        model, temperature, force, strain, torque, end_rotation, gauge_alpha, rest_helix, shape, path_axis
    )
    pre = _pre_status(model, p, g, gauge_alpha)
    warm = path_axis is not None
    ga = math.nan if gauge_alpha is None else float(gauge_alpha)
    o = _run(p, _pack_grid(p, g), g.n, g.S, warm, tol, max_iter, pre=pre, gauge_alpha=ga, stop=stop)
    if fallback:
        _fall_back(p, g, o, pre, warm, tol, max_iter, ga)
    res = _result(p, g, o, tol)
    res.dims, res.coords = dims, coords
    return res


def floor_evaluations(scene: Scene | Model, temperature, force=None, strain=None) -> tuple[float, "_Out"]:
    """The per-point floor of :func:`equilibrium` (for ``tcpa benchmark``): the kernel's
    ``floor`` on the same points, one evaluation of the balance equations and their Jacobian and
    one 3x3 Newton solve per point from the as-made rest, no Newton logic. Returns (wall time
    [s], the outputs: ``alpha``, ``l`` and ``tau_i`` hold the scaled start plus the step,
    ``residual`` the balance norm at the start)."""
    import time

    model = _controlled(scene if isinstance(scene, Model) else build_model(scene), force, strain)
    p = _Problem(model)
    shape = _input_shape(model.scene, temperature, force, strain, None, None, None)
    g = _prepare_grid(model, temperature, force, strain, None, None, None, None, shape, None)
    P = _pack_grid(p, g)
    out = _Out.empty(g.n, False)
    t0 = time.perf_counter()
    p.kernel.floor(int(g.S), *P.args, *p.flags, *out.arrays[1:])
    return time.perf_counter() - t0, out


def _path_axis(path_axis, shape: tuple, dims: tuple = ()) -> int | None:
    """``path_axis`` (an axis, or the name of a dimension) as a non-negative axis, checked."""
    if path_axis is None:
        return None
    if isinstance(path_axis, bool) or not isinstance(path_axis, (int, np.integer)):
        raise ValueError(
            f"path_axis = {path_axis!r}: expected an axis of the inputs or the name of a dimension "
            f"(dimensions: {', '.join(dims) or 'none'})"
        )
    if not -len(shape) <= path_axis < len(shape):
        raise ValueError(
            f"path_axis = {path_axis}: the inputs broadcast to shape {shape}, which has no "
            f"axis {path_axis} (give array inputs with that axis, or path_axis=None)"
        )
    return int(path_axis) % len(shape)


def _result(p: _Problem, g: _Grid, o: _Out, tol: float) -> EquilibriumResult:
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


def _fall_back(p: _Problem, g: _Grid, o: _Out, pre, warm: bool, tol: float, max_iter: int, ga: float) -> None:
    """Continue the points that failed (not converged, not past a limit point, not decided
    before the solve) from the unloaded rest state, in place on ``o``; on paths, mark the folds
    the new solutions reveal."""
    st = o.status
    c = o.status_counts()
    if c[Status.NO_CONVERGENCE] + c[Status.INADMISSIBLE] + c[Status.STRAIGHTENED] == 0:
        return
    retry = np.flatnonzero((st == Status.NO_CONVERGENCE) | (st == Status.INADMISSIBLE) | (st == Status.STRAIGHTENED))
    if pre is not None and retry.size:
        retry = retry[pre[retry] < 0]
    if not retry.size:
        return
    b = g.batch(retry)
    y, its, conv, fold = _continuation(p, b, tol, max_iter)
    o.iterations[retry] += its
    idx = np.flatnonzero(conv)
    if not idx.size:
        return
    # Finish at the points themselves (the homotopy ends at t = 1 up to rounding).
    f = _solve_flat(p, b.take(idx), y[:, idx], tol, max_iter, gauge_alpha=ga)
    good = f.status == Status.CONVERGED
    if not good.any():
        return
    ii = retry[idx[good]]
    o.put(ii, f, good)
    old = np.bincount(o.status[ii], minlength=N_STATUS)
    o.status[ii[fold[idx[good]]]] = Status.FOLD
    o.recount(old, ii)
    o.iterations[ii] += f.iterations[good]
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


def _input_shape(sc, temperature, force, strain, torque, end_rotation, rest_helix) -> tuple:
    """The broadcast shape of the inputs, with the argument named when they do not broadcast."""
    named = {
        "temperature": temperature,
        "force": force,
        "strain": strain,
        "torque": torque,
        "end_rotation": end_rotation,
        **{f"rest_helix[{k!r}]": v for k, v in (rest_helix or {}).items()},
    }
    shapes = {k: np.shape(v) for k, v in named.items() if v is not None}
    try:
        return np.broadcast_shapes(*shapes.values())
    except ValueError:
        raise ValueError(
            "the inputs do not broadcast together: " + ", ".join(f"{k} has shape {v}" for k, v in shapes.items())
        ) from None


def _empty_result(shape, sc, tol, free) -> EquilibriumResult:
    """The result of a batch with no points (every array of ``shape``, which has a zero)."""
    f, i, b = np.empty(shape), np.zeros(shape, dtype=np.int64), np.zeros(shape, dtype=bool)
    return EquilibriumResult(
        alpha=f,
        l=f.copy(),
        tau_i=f.copy(),
        torque=f.copy(),
        force=f.copy(),
        strain=f.copy(),
        temperature=f.copy(),
        converged=b,
        residual=f.copy(),
        iterations=i,
        stable=b.copy(),
        min_eigenvalue=f.copy(),
        status=np.zeros(shape, dtype=np.int8),
        fiber_area=sc.fiber_area,
        tol=tol,
        free=free,
    )
