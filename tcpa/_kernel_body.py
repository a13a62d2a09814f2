"""The solver body every generated kernel shares (see :mod:`tcpa.kernel`).

This file is not used as a module: :mod:`tcpa.kernel` copies the text below the marker line into
each generated kernel module, after a prelude that defines, for one effect set, the parameter
row numbers, ``MATERIAL_BIT`` (the frame effect's bit), ``_elastic_q`` (the sum of the strain
effects' formulas, each under its bit of the run-time ``mask``) and the load-work formulas ``_work_force``, ``_work_torque``. The prelude
below only gives those names placeholder values so that the file reads as Python.

The Newton iteration runs in scaled coordinates ``y = (alpha, l/l_0, lambda l_0)``, ``lambda`` the
linking rate; convergence is judged on the balance equations in physical units (``_norms``).
Performance notes (measured with ``tcpa benchmark``): the per-point loop body is inlined
(``inline="always"``) into the ``prange`` loop of ``solve``; called as a separate function with a
dozen array arguments it ran two to three times slower, more than the Newton step itself
costs. Numba inlines a call of at most 30 arguments only (more become a ``*args`` call), hence
the tuples of arrays. The inlined derivatives have one call site in the Newton loop, so they are
compiled once.
"""

import math

import numpy as np
from numba import njit, prange

_opts = dict(cache=True, fastmath={"contract", "arcp", "reassoc"}, nogil=True, error_model="numpy")
A0, L0, T00, LINK0, R, K, LINK, AFIX, LS, ES = range(10)
NP = 10
MATERIAL_BIT = 0


def _elastic_q(k, t, i, p, mask):  # placeholder: generated per effect set
    raise NotImplementedError


def _work_force(c, s, R):  # placeholder: the formula of tcpa.effects.work_force
    raise NotImplementedError


def _work_torque(il, K):  # placeholder: the formula of tcpa.effects.work_torque
    raise NotImplementedError


# ---- BODY ----
@njit(**_opts)
def elastic_x(a, l, ti, p, mask):
    """Elastic energy, gradient (3) and Hessian (aa, ll, ii, al, ai, li) in x = (alpha, l, tau_i)."""
    return _elastic_cs(math.cos(a), math.sin(a), 1.0 / l, ti, p, mask)


@njit(inline="always", **_opts)
def _elastic_cs(c, s, il, ti, p, mask):
    """:func:`elastic_x` from cos(alpha), sin(alpha) and 1/l."""
    il2 = il * il
    kap = c * il
    tau = ti + s * il
    e, gk, gt, gi, hkk, htt, hii, hkt, hki, hti = _elastic_q(kap, tau, ti, p, mask)
    # Columns of dq/dx: (d kappa, d tau, d tau_i) / d(alpha, l, tau_i).
    ka, ta = -s * il, c * il
    kl, tl = -c * il2, -s * il2
    ga = gk * ka + gt * ta
    gl = gk * kl + gt * tl
    gti = gt + gi
    # u^T Hq v for the columns u, v (the tau_i column is (0, 1, 1)).
    qa_k = hkk * ka + hkt * ta
    qa_t = hkt * ka + htt * ta
    qa_i = hki * ka + hti * ta
    ql_k = hkk * kl + hkt * tl
    ql_t = hkt * kl + htt * tl
    ql_i = hki * kl + hti * tl
    haa = ka * qa_k + ta * qa_t
    hal = kl * qa_k + tl * qa_t
    hll = kl * ql_k + tl * ql_t
    hai = qa_t + qa_i
    hli = ql_t + ql_i
    hii_x = htt + 2.0 * hti + hii
    # Second derivatives of kappa and tau in (alpha, l).
    il3 = il2 * il
    haa += gk * (-c * il) + gt * (-s * il)
    hal += gk * (s * il2) + gt * (-c * il2)
    hll += gk * (2.0 * c * il3) + gt * (2.0 * s * il3)
    return e, ga, gl, gti, haa, hll, hii_x, hal, hai, hli


@njit(inline="always", **_opts)
def _derivs(y0, y1, y2, p, force_control, clamped, mask):
    """The NW quantities w of a point (a tuple, held in registers): the scaled gradient w[0:3] and
    Hessian w[3:9] (00,11,22,01,02,12) in y; w[9:12] = x; w[12:14] = elastic (dU/dalpha, dU/dl)
    for the reactions; w[14:16] = cos, sin of alpha."""
    Ls = p[LS]
    iLs = p[ILS]
    a = y0
    l = Ls * y1
    iy1 = 1.0 / y1
    il = iLs * iy1
    if ((mask & MATERIAL_BIT) != 0):
        ti = p[T00]
    else:
        ti = y2 * iLs - il
    c, s = math.cos(a), math.sin(a)
    e, ga, gl, gti, haa, hll, hii, hal, hai, hli = _elastic_cs(c, s, il, ti, p, mask)
    ge_a, ge_l = ga, gl
    if force_control:
        wa, waa = _work_force(c, s, p[R])
        ga += wa
        haa += waa
    if not clamped:  # on a clamped end the linking rate is held: W_K is constant
        wl, wi, wll = _work_torque(il, p[K])
        gl += wl
        gti += wi
        hll += wll
    if ((mask & MATERIAL_BIT) != 0):
        m1 = 0.0
        m2 = 0.0
    else:
        m1 = iLs * iy1 * iy1
        m2 = iLs
    iE = p[IES]
    h11 = Ls * Ls * hll + 2.0 * Ls * m1 * hli + m1 * m1 * hii
    if not ((mask & MATERIAL_BIT) != 0):
        h11 -= 2.0 * gti * m1 * iy1
    return (ga * iE, (Ls * gl + m1 * gti) * iE, m2 * gti * iE, haa * iE, h11 * iE, m2 * m2 * hii * iE,
            (Ls * hal + m1 * hai) * iE, m2 * hai * iE, (Ls * m2 * hli + m1 * m2 * hii) * iE,
            a, l, ti, ge_a, ge_l, c, s)


@njit(inline="always", **_opts)
def _free_system(w, free, nf, A, g):
    """The gradient g and Hessian A in the free directions (the free sets are (0, 1, 2),
    (0, 1), (1, 2), (0), (1) or none)."""
    if nf == 3:
        g[0], g[1], g[2] = w[0], w[1], w[2]
        A[0, 0], A[1, 1], A[2, 2] = w[3], w[4], w[5]
        A[0, 1] = A[1, 0] = w[6]
        A[0, 2] = A[2, 0] = w[7]
        A[1, 2] = A[2, 1] = w[8]
    elif nf == 2:
        if free[0] == 0:
            g[0], g[1] = w[0], w[1]
            A[0, 0], A[1, 1] = w[3], w[4]
            A[0, 1] = A[1, 0] = w[6]
        else:
            g[0], g[1] = w[1], w[2]
            A[0, 0], A[1, 1] = w[4], w[5]
            A[0, 1] = A[1, 0] = w[8]
    elif nf == 1:
        if free[0] == 0:
            g[0], A[0, 0] = w[0], w[3]
        else:
            g[0], A[0, 0] = w[1], w[4]


@njit(inline="always", **_opts)
def _newton_step(w, free, nf, A, g, d, full, M):
    """The Newton step (d alpha, d y1, d y2) from the derivatives w, zero in fixed directions:
    by cofactors from w directly when the free Hessian is well away from singular, else by
    :func:`_solve_pivoted` (A, g, d, full, M are its workspace)."""
    if nf == 3:
        a00, a01, a02, a11, a12, a22 = w[3], w[6], w[7], w[4], w[8], w[5]
        c00 = a11 * a22 - a12 * a12
        c01 = a02 * a12 - a01 * a22
        c02 = a01 * a12 - a02 * a11
        c11 = a00 * a22 - a02 * a02
        c12 = a01 * a02 - a00 * a12
        c22 = a00 * a11 - a01 * a01
        det = a00 * c00 + a01 * c01 + a02 * c02
        sc = max(max(abs(a00), abs(a11)), max(abs(a22), max(abs(a01), max(abs(a02), abs(a12)))))
        if abs(det) > 1e-10 * sc * sc * sc:
            idet = -1.0 / det
            g0, g1, g2 = w[0], w[1], w[2]
            return ((c00 * g0 + c01 * g1 + c02 * g2) * idet, (c01 * g0 + c11 * g1 + c12 * g2) * idet,
                    (c02 * g0 + c12 * g1 + c22 * g2) * idet)
    elif nf == 2:
        first = free[0] == 0  # (alpha, l) free, else (l, twist)
        a, b, c = (w[3], w[6], w[4]) if first else (w[4], w[8], w[5])
        g0, g1 = (w[0], w[1]) if first else (w[1], w[2])
        det = a * c - b * b
        sc = max(abs(a), max(abs(b), abs(c)))
        if abs(det) > 1e-10 * sc * sc:
            idet = 1.0 / det
            e0 = -(c * g0 - b * g1) * idet
            e1 = -(a * g1 - b * g0) * idet
            return (e0, e1, 0.0) if first else (0.0, e0, e1)
    elif nf == 1:
        if free[0] == 0 and w[3] != 0.0:
            return -w[0] / w[3], 0.0, 0.0
        if free[0] == 1 and w[4] != 0.0:
            return 0.0, -w[1] / w[4], 0.0
    _free_system(w, free, nf, A, g)
    _solve_pivoted(A, g, nf, d, M)
    full[0] = full[1] = full[2] = 0.0
    for a in range(nf):
        full[free[a]] = d[a]
    return full[0], full[1], full[2]


@njit(**_opts)
def _solve_pivoted(A, g, nf, d, M):
    """Solve A d = -g for nf <= 3 by Gaussian elimination with partial pivoting (A, g kept;
    M is a 3 x 4 workspace): the step where the free Hessian is nearly singular."""
    scale = 0.0
    for i in range(nf):
        for j in range(nf):
            M[i, j] = A[i, j]
            scale = max(scale, abs(A[i, j]))
        M[i, 3] = -g[i]
    tiny = 1e-14 * (scale + 1e-300)
    for c in range(nf):
        piv = c
        for r in range(c + 1, nf):
            if abs(M[r, c]) > abs(M[piv, c]):
                piv = r
        if piv != c:
            for j in range(4):
                M[c, j], M[piv, j] = M[piv, j], M[c, j]
        if abs(M[c, c]) < tiny:
            M[c, c] = tiny if M[c, c] >= 0 else -tiny  # a singular direction: a tiny shift
        for r in range(c + 1, nf):
            f = M[r, c] / M[c, c]
            for j in range(c, 4):
                M[r, j] -= f * M[c, j]
    for c in range(nf - 1, -1, -1):
        s = M[c, 3]
        for j in range(c + 1, nf):
            s -= M[c, j] * d[j]
        d[c] = s / M[c, c]


@njit(inline="always", **_opts)
def _eig_min(A, nf, hint):
    """(smallest eigenvalue, number of negative eigenvalues) of a symmetric nf x nf matrix;
    ``hint``: a nearby smallest eigenvalue (a path's previous point), or NaN."""
    if nf == 1:
        return A[0, 0], 1 if A[0, 0] < 0 else 0
    if nf == 2:
        tr = A[0, 0] + A[1, 1]
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[0, 1]
        disc = math.sqrt(max(0.25 * tr * tr - det, 0.0))
        lo, hi = 0.5 * tr - disc, 0.5 * tr + disc
        return lo, (1 if lo < 0 else 0) + (1 if hi < 0 else 0)
    # 3 x 3: the smallest root of the characteristic cubic f(x) = det(x I - A) by Newton from
    # Gershgorin's lower bound: left of the smallest root f is negative, increasing and concave,
    # so the iterates rise to it without overshooting, quadratically at a simple root. Near a
    # double root (slow) the closed form below takes over.
    a00, a01, a02, a11, a12, a22 = A[0, 0], A[0, 1], A[0, 2], A[1, 1], A[1, 2], A[2, 2]
    c2 = a00 + a11 + a22
    c1 = (a00 * a11 - a01 * a01) + (a00 * a22 - a02 * a02) + (a11 * a22 - a12 * a12)
    c0 = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02)
    x = min(a00 - abs(a01) - abs(a02), min(a11 - abs(a01) - abs(a12), a22 - abs(a02) - abs(a12)))
    sc = abs(a00) + abs(a11) + abs(a22) + abs(a01) + abs(a02) + abs(a12)
    if math.isfinite(hint):
        # Start just below the hint when it is below the smallest root, that is when A - x0 I
        # is positive definite (every pivot of its LDL^T positive): then two or three steps.
        x0 = hint - 1e-2 * abs(hint) - 1e-6 * sc
        if x0 > x:
            d1 = a00 - x0
            if d1 > 0.0:
                l10, l20 = a01 / d1, a02 / d1
                d2 = (a11 - x0) - l10 * a01
                if d2 > 0.0:
                    r12 = a12 - l20 * a01
                    if (a22 - x0) - l20 * a02 - r12 * r12 / d2 > 0.0:
                        x = x0
    done = False
    for _ in range(8):
        f = ((x - c2) * x + c1) * x - c0
        fp = (3.0 * x - 2.0 * c2) * x + c1
        if not (f < 0.0 and fp > 0.0):
            done = f >= 0.0  # at the root (to rounding), or not finite
            break
        dx = -f / fp
        x += dx
        if dx <= 1e-15 * sc:
            done = True
            break
    if done and math.isfinite(x):
        sm = c2 - x  # the other two eigenvalues: their sum and product
        pr = c1 - x * sm
        n12 = (1 if pr < 0.0 else (2 if sm < 0.0 else 0)) if pr != 0.0 else (1 if sm < 0.0 else 0)
        return x, (1 if x < 0.0 else 0) + n12
    p1 = A[0, 1] ** 2 + A[0, 2] ** 2 + A[1, 2] ** 2
    q = (A[0, 0] + A[1, 1] + A[2, 2]) / 3.0
    if p1 == 0.0:
        e0, e1, e2 = A[0, 0], A[1, 1], A[2, 2]
    else:
        p2 = (A[0, 0] - q) ** 2 + (A[1, 1] - q) ** 2 + (A[2, 2] - q) ** 2 + 2.0 * p1
        pp = math.sqrt(p2 / 6.0)
        b00, b11, b22 = (A[0, 0] - q) / pp, (A[1, 1] - q) / pp, (A[2, 2] - q) / pp
        b01, b02, b12 = A[0, 1] / pp, A[0, 2] / pp, A[1, 2] / pp
        detb = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02)
        r = min(max(0.5 * detb, -1.0), 1.0)
        phi = math.acos(r) / 3.0
        e0 = q + 2.0 * pp * math.cos(phi)
        e2 = q + 2.0 * pp * math.cos(phi + 2.0 * math.pi / 3.0)
        e1 = 3.0 * q - e0 - e2
    lo = min(e0, min(e1, e2))
    neg = (1 if e0 < 0 else 0) + (1 if e1 < 0 else 0) + (1 if e2 < 0 else 0)
    return lo, neg


_HALF_PI = 0.5 * math.pi
NW = 16  # quantities _derivs gives per point
_NO_W = (np.nan,) * NW  # (a tuple of that type before the first evaluation)
# Two slots after the NP parameter rows: 1/l_0 and 1/E_s of the point (set by _derived).
ILS = NP
IES = NP + 1


@njit(inline="always", **_opts)
def _params(PC):
    """A point's parameter vector: the constant rows, then room for the derived slots."""
    p = np.empty(NP + 2)
    p[:NP] = PC
    return p


@njit(inline="always", **_opts)
def _derived(p):
    """Set the derived slots once per point (divisions taken out of every evaluation)."""
    p[ILS] = 1.0 / p[LS]
    p[IES] = 1.0 / p[ES]


@njit(inline="always", **_opts)
def _fix(y, p, force_control, clamped, mask):
    if not force_control:
        y[0] = p[AFIX]
    if clamped:
        y[2] = p[LINK] * p[LS]
        if ((mask & MATERIAL_BIT) != 0):
            y[1] = 1.0 / ((p[LINK] - p[T00]) * p[LS])


@njit(inline="always", **_opts)
def _norms(w, p, free, nf):
    """(max, 2-norm) of the balance equations of MODEL.md section 3 at the point of ``w``, in
    physical units: each free equation is a moment [N m], divided by the scene's moment scale
    ``(B + C_tot)/l_0`` plus the moments of the imposed loads ``|R| l + |K|``.

    The solver's scaled gradient ``w[0:3]`` maps to the equations as ``l dPi/dalpha = g0 l/l_0``,
    ``(dPi/dtau_i + l^2 dPi/dl) = g1 (l/l_0)^2`` and ``dPi/dtau_i = g2`` (all over the moment
    scale); with both l and tau_i free the second is replaced by ``-l^2 dPi/dl = g2 - g1 (l/l_0)^2``,
    so the residual is exactly the largest of the printed equations. So a coil that runs off to ``l >> l_0`` no longer looks converged because its
    gradient falls like ``1/l^2``."""
    y1 = w[10] * p[ILS]
    if not (math.isfinite(y1) and y1 > 0.0):
        return np.inf, np.inf
    iscale = 1.0 / (1.0 + (abs(p[R]) * w[10] + abs(p[K])) * p[IES] * p[ILS])
    f0 = nf > 0 and free[0] == 0
    f2 = nf > 0 and free[nf - 1] == 2
    f1 = nf - (1 if f0 else 0) - (1 if f2 else 0) > 0
    mx = 0.0
    s2 = 0.0
    if f0:
        v = w[0] * y1 * iscale
        mx = abs(v)
        s2 = v * v
    if f1:
        v = w[1] * y1 * y1
        if f2:  # both free: check -l^2 dPi/dl itself, as the printed equation
            v = w[2] - v
        v *= iscale
        mx = max(mx, abs(v))
        s2 += v * v
    if f2:
        v = w[2] * iscale
        mx = max(mx, abs(v))
        s2 += v * v
    if not math.isfinite(s2):  # max() would silently drop a NaN
        return np.inf, np.inf
    return mx, math.sqrt(s2)


@njit(inline="always", **_opts)
def _free_set(force_control, clamped, mask):
    free = np.empty(3, dtype=np.int64)
    nf = 0
    if force_control:
        free[nf] = 0
        nf += 1
    if not (((mask & MATERIAL_BIT) != 0) and clamped):
        free[nf] = 1
        nf += 1
    if not ((mask & MATERIAL_BIT) != 0) and not clamped:
        free[nf] = 2
        nf += 1
    return free, nf


@njit(inline="always", **_opts)
def _load(p, PV, VI, i):
    """Point i's varying parameters into p (rows VI of the full parameter vector)."""
    for k in range(VI.shape[0]):
        p[VI[k]] = PV[k, i]


@njit(inline="always", **_opts)
def _solve_point(y, p, force_control, clamped, mask, tol, max_iter,
                 free, nf, yt, A, g, d, full, M, wout):
    """Damped Newton for one point, in place on y; returns (residual, iterations, finite) and
    writes the derivatives at y to wout.

    One loop with one evaluation site (the start, then every trial step of the backtracking
    line search), so the inlined derivatives are compiled once per solver. The iterate, the
    step and the derivatives are scalars and tuples (registers), not arrays."""
    _fix(y, p, force_control, clamped, mask)
    y0, y1, y2 = y[0], y[1], y[2]
    t0, t1, t2 = y0, y1, y2
    da = du = dw = 0.0
    ok = True
    trial = False  # evaluating a trial step (else the start)
    r = np.inf
    r0 = np.inf
    k = 0
    stall = 0
    t = 1.0
    ls = 0
    w = _NO_W
    while True:
        w2 = _derivs(t0, t1, t2, p, force_control, clamped, mask)
        rt, rt2 = _norms(w2, p, free, nf)
        if trial:
            # Backtracking on the residual norm (saddles are equilibria too: no energy descent),
            # at most seven trials.
            if not (rt2 <= (1.0 - 1e-4 * t) * r0) and ls < 6:
                t *= 0.5
                ls += 1
                t0, t1, t2 = y0 + t * da, y1 + t * du, y2 + t * dw
                continue
            # No decrease three times running: the point has stalled (no solution near).
            stall = 0 if rt2 < r0 else stall + 1
            k += 1
        y0, y1, y2 = t0, t1, t2
        w = w2
        r, r0 = rt, rt2
        if not math.isfinite(r):
            ok = False
            break
        if not (r >= tol and k < max_iter and stall < 3 and nf > 0):
            break
        da, du, dw = _newton_step(w, free, nf, A, g, d, full, M)
        # Keep the step in the domain: |d alpha| <= 0.3, l > 0, |alpha| < pi/2.
        s = 1.0
        if abs(da) > 0.3:
            s = min(s, 0.3 / abs(da))
        if du < -0.5 * y1:
            s = min(s, -0.5 * y1 / du)
        lim = 0.5 * (abs(y2) + 0.1)
        if abs(dw) > lim:
            s = min(s, lim / abs(dw))
        room = (_HALF_PI - y0) if da > 0 else (y0 + _HALF_PI)
        if abs(da) * s > 0.9 * room:
            s = 0.9 * room / abs(da)
        if not math.isfinite(s):
            ok = False
            break
        t = s
        ls = 0
        trial = True
        t0, t1, t2 = y0 + t * da, y1 + t * du, y2 + t * dw
    y[0], y[1], y[2] = y0, y1, y2
    for a in range(NW):
        wout[a] = w[a]
    return (r if ok else np.inf), k, ok


# Status codes (tcpa.status.Status; tests check they agree) and classification margins: within
# STRAIGHT [rad] of pi/2 a helix counts as straightened (every equation carries cos(alpha), so a
# small residual there certifies no helix); an unconverged iterate past RUNAWAY l_0 is running
# off to the straight rod; scaled eigenvalues are O(1), a zero mode shows as ~1e-16.
S_CONVERGED, S_NO_CONVERGENCE, S_INADMISSIBLE, S_FOLD, S_LIMIT_POINT, S_STRAIGHTENED = 0, 1, 2, 5, 6, 7
STRAIGHT = 1e-4
RUNAWAY = 100.0
STABLE_EPS = 1e-9


@njit(inline="always", **_opts)
def _classify(conv, a, l, ti, y1):
    """The status of a solve that ended at helix (a, l, ti), y1 = l / l_0 (tcpa.solver)."""
    fin = math.isfinite(a) and math.isfinite(l) and math.isfinite(ti)
    admissible = a > 0.0 and a < _HALF_PI - STRAIGHT and l > 0.0 and fin
    if conv:
        st = S_CONVERGED if admissible else S_INADMISSIBLE
    else:
        st = S_NO_CONVERGENCE
        # Pushed out of the domain (alpha -> 0, l -> 0): no admissible helix.
        if a <= 1e-6 or not math.isfinite(l) or l <= 0.0:
            st = S_INADMISSIBLE
    # Run off toward the straight rod (l without bound, or alpha at pi/2): say so.
    if (not conv or not admissible) and not math.isnan(y1) and (a >= _HALF_PI - STRAIGHT or y1 > RUNAWAY):
        st = S_STRAIGHTENED
    return st


@njit(inline="always", **_opts)
def _run_range(lo, hi, n_steps, warm, given, params, pre, ga, force_control, clamped, mask, tol, max_iter, outs,
               counts):
    """Points lo .. hi - 1 of :func:`solve`, serially (everything here is inlined: a call per
    point with array arguments costs more than the Newton step itself). ``params`` and ``outs``
    are tuples of :func:`solve`'s arrays (a call of more than 30 arguments is not inlined)."""
    PC, PG, GR, PS, SR, PV, VI = params
    Y, ALPHA, L, TI, TQ, FO, SN, RES, ITS, ST, EIG, NEG, STABLE = outs
    free, nf = _free_set(force_control, clamped, mask)
    y, yt, w = np.empty(3), np.empty(3), np.empty(NW)
    A, g, d, full, M = np.empty((3, 3)), np.empty(3), np.zeros(3), np.zeros(3), np.empty((3, 4))
    y1 = np.empty(3)
    p = _params(PC)  # one point's parameters: constant rows once, group rows per group, ...
    has_pre = pre.shape[0] > 0
    q_cur = -1
    prev_conv = False  # the previous point of the path converged (warm start from it)
    prev2 = False  # ... and the one before it too (secant predictor)
    prev_ok = False  # the previous point's status was CONVERGED (before fold marks)
    seen = False  # a limit point was met earlier on this path
    prev_okc = False  # the previous point converged (CONVERGED or FOLD)
    prev_neg = 0
    g_last = np.nan
    isg = np.nan
    eig_prev = np.nan
    for i in range(lo, hi):
        q = i // n_steps
        j = i - q * n_steps
        if q != q_cur:
            q_cur = q
            for k in range(GR.shape[0]):
                p[GR[k]] = PG[k, q]
            prev_conv = prev2 = prev_ok = seen = prev_okc = False
        for k in range(SR.shape[0]):
            p[SR[k]] = PS[k, j]
        for k in range(VI.shape[0]):
            p[VI[k]] = PV[k, i]
        _derived(p)
        if has_pre and pre[i] >= 0:  # decided before the solve (non-finite input, ...)
            ST[i] = pre[i]
            counts[pre[i]] += 1
            ALPHA[i] = L[i] = TI[i] = TQ[i] = FO[i] = SN[i] = EIG[i] = np.nan
            RES[i] = np.inf
            ITS[i] = 0
            NEG[i] = 0
            STABLE[i] = False
            prev_conv = prev2 = prev_ok = prev_okc = False
            continue
        if warm and prev_conv:
            if prev2:
                # Secant predictor from the two previous solutions: on a smooth path one
                # Newton step then usually suffices.
                for a in range(3):
                    t_ = y[a]
                    y[a] = 2.0 * y[a] - y1[a]
                    y1[a] = t_
            else:
                for a in range(3):
                    y1[a] = y[a]
        elif given:
            y[0], y[1], y[2] = Y[0, i], Y[1, i], Y[2, i]
        else:  # the as-made rest helix, adapted to the fixed coordinates
            y[0] = p[A0]
            y[1] = p[L0] / p[LS]
            y[2] = p[LINK0] * p[LS]
        r, k, ok = _solve_point(y, p, force_control, clamped, mask, tol,
                                max_iter, free, nf, yt, A, g, d, full, M, w)
        conv = ok and r < tol
        a_, l_, ti_ = w[9], w[10], w[11]
        st = _classify(conv, a_, l_, ti_, y[1])
        eig, neg = _inspect_w(w, free, nf, A, g, eig_prev if (warm and prev_conv) else np.nan)
        eig_prev = eig
        if warm:
            prev2 = prev_conv and conv
            prev_conv = conv
            ok_st = st == S_CONVERGED
            # A warm start that fails where its predecessor converged: the path reached a
            # limit load (a fold); beyond it a converged point may be on another branch.
            limit = (not ok_st) and prev_ok
            seen = seen or limit
            prev_ok = ok_st
            if not ok_st and seen:
                st = S_LIMIT_POINT
            if ok_st and seen and not limit:
                st = S_FOLD
            okc = st == S_CONVERGED or st == S_FOLD
            # A change in the number of negative eigenvalues between neighbours: a fold or
            # branch point.
            if okc and prev_okc and neg != prev_neg:
                st = S_FOLD
            prev_okc = okc
            prev_neg = neg
        if given:
            Y[0, i], Y[1, i], Y[2, i] = y[0], y[1], y[2]
        ST[i] = st
        counts[st] += 1
        ITS[i] = k
        NEG[i] = neg
        if st == S_CONVERGED or st == S_FOLD:
            ALPHA[i], L[i], TI[i] = a_, l_, ti_
            RES[i] = r
            EIG[i] = eig
            STABLE[i] = eig > STABLE_EPS
            # Reactions: the end torque -l^2 dU/dl on a clamped end (else the load), the axial
            # force dU/dalpha / cos(alpha) under displacement control (else the load).
            TQ[i] = -l_ * l_ * w[13] if clamped else p[K]
            FO[i] = w[12] / w[14] if not force_control else p[R]
            if force_control:
                g0 = p[A0] if math.isnan(ga) else ga
                if g0 != g_last:  # the gauge angle is one per group, mostly: its sine once
                    g_last = g0
                    isg = 1.0 / math.sin(g0)
                SN[i] = w[15] * isg - 1.0
            else:
                SN[i] = np.nan
        else:
            ALPHA[i] = L[i] = TI[i] = TQ[i] = FO[i] = SN[i] = EIG[i] = np.nan
            RES[i] = r  # the final residual, kept for a homotopy step (the result shows +inf)
            STABLE[i] = False


@njit(parallel=True, **_opts)
def solve(n_steps, warm, given, PC, PG, GR, PS, SR, PV, VI, pre, ga, force_control, clamped, mask,
          tol, max_iter, Y, ALPHA, L, TI, TQ, FO, SN, RES, ITS, ST, EIG, NEG, STABLE, COUNTS):
    """Equilibria of n points in groups of ``n_steps`` (point i is step ``i % n_steps`` of group
    ``i // n_steps``), in parallel over chunks of points (of whole groups when ``warm``).

    Parameters of point i: the constant rows PC (NP,), then rows GR from PG[:, group], rows SR
    from PS[:, step], rows VI from PV[:, i]. ``warm``: the groups are paths, each point started
    from its predecessor's solution when that converged (secant predictor from two), and limit
    points and folds along the path are marked; else (and at a path's first point) each point
    starts from Y[:, i] if ``given``, from the as-made rest helix otherwise. ``pre`` (n,) int8,
    or empty: a status >= 0 decided before the solve (the point is skipped). ``ga``: the gauge
    helix angle of the strain output (NaN: the as-made alpha_0). ``max_iter = 0`` inspects the
    start without iterating.

    Outputs per point: Y (3, n) the final iterate; the helix ALPHA [rad], L [m], TI [rad/m], end
    torque TQ [N m], axial force FO [N], strain SN (force control; NaN otherwise), residual RES
    (also where the status is not converged),
    ITS iterations, status ST, smallest scaled Hessian eigenvalue EIG and negative count NEG in
    the free directions, STABLE. Points that did not converge hold NaN. Y is written only when
    ``given`` (it is then the start and the final iterate). COUNTS (chunks, 8), zeros: the number
    of points of each status per chunk (its first dimension bounds the number of chunks).
    """
    n = ST.shape[0]
    if n == 0:
        return
    units = (n + n_steps - 1) // n_steps if warm else n  # what a chunk holds whole
    nchunk = min(units, COUNTS.shape[0])
    per = (units + nchunk - 1) // nchunk
    step = per * n_steps if warm else per
    for c in prange(nchunk):
        lo = c * step
        hi = min(n, lo + step)
        if lo < hi:
            _run_range(lo, hi, n_steps, warm, given, (PC, PG, GR, PS, SR, PV, VI), pre, ga, force_control,
                       clamped, mask, tol, max_iter, (Y, ALPHA, L, TI, TQ, FO, SN, RES, ITS, ST, EIG, NEG, STABLE),
                       COUNTS[c])


@njit(inline="always", **_opts)
def _inspect_w(w, free, nf, A, g, hint):
    """(smallest eigenvalue, negative count) of the scaled Hessian in w, free directions
    (``hint``: see :func:`_eig_min`)."""
    if nf == 0:
        return np.inf, 0
    if not math.isfinite(w[3] + w[4] + w[5] + w[6] + w[7] + w[8]):
        return -np.inf, 3
    _free_system(w, free, nf, A, g)
    return _eig_min(A, nf, hint)


@njit(**_opts)
def derivatives(Y, PC, PV, VI, force_control, clamped, mask):
    """The NW per-point quantities of ``_derivs`` for every column of Y (for tests and tools)."""
    n = Y.shape[1]
    W = np.empty((NW, n))
    p = _params(PC)
    for i in range(n):
        _load(p, PV, VI, i)
        _derived(p)
        w = _derivs(Y[0, i], Y[1, i], Y[2, i], p, force_control, clamped, mask)
        for k in range(NW):
            W[k, i] = w[k]
    return W
