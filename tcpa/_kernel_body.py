"""The solver body every generated kernel shares (see :mod:`tcpa.kernel`).

This file is not used as a module: :mod:`tcpa.kernel` copies the text below the marker line into
each generated kernel module, after a prelude that defines, for one effect set, the parameter
row numbers, ``MATERIAL_BIT`` (the frame effect's bit), ``_elastic_q`` (the sum of the strain
effects' formulas, each under its bit of the run-time ``mask``) and the load-work formulas ``_work_force``, ``_work_torque``. The prelude
below only gives those names placeholder values so that the file reads as Python.

The Newton iteration runs in scaled coordinates ``y = (alpha, l/l_0, lambda l_0)``, ``lambda`` the
linking rate; convergence is judged on the balance equations in physical units (``_norms``).
Performance notes (measured with ``tcpa benchmark``): the per-point loop bodies are inlined
(``inline="always"``) into the ``prange`` loops; called as separate functions with a dozen array
arguments they ran two to three times slower, more than the Newton step itself costs.
"""

import math

import numpy as np
from numba import njit, prange

_opts = dict(cache=True, fastmath={"contract", "arcp", "reassoc"}, nogil=True, error_model="numpy")
A0, L0, T00, LINK0, R, K, LINK, AFIX, LS, ES = range(10)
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


@njit(**_opts)
def _derivs(y0, y1, y2, p, force_control, clamped, mask, out):
    """Scaled gradient out[0:3] and Hessian out[3:9] (00,11,22,01,02,12) in y; out[9:12] = x;
    out[12:14] = elastic (dU/dalpha, dU/dl) for the reactions."""
    Ls = p[LS]
    a = y0
    l = Ls * y1
    il = 1.0 / l
    if ((mask & MATERIAL_BIT) != 0):
        ti = p[T00]
    else:
        ti = y2 / Ls - il
    c, s = math.cos(a), math.sin(a)
    e, ga, gl, gti, haa, hll, hii, hal, hai, hli = _elastic_cs(c, s, il, ti, p, mask)
    out[12] = ga
    out[13] = gl
    if force_control:
        wa, waa = _work_force(c, s, p[R])
        ga += wa
        haa += waa
    if not clamped:  # on a clamped end the linking rate is held: W_K is constant
        wl, wi, wll = _work_torque(il, p[K])
        gl += wl
        gti += wi
        hll += wll
    iLs = 1.0 / Ls
    if ((mask & MATERIAL_BIT) != 0):
        m1 = 0.0
        m2 = 0.0
    else:
        m1 = iLs / (y1 * y1)
        m2 = iLs
    iE = 1.0 / p[ES]
    out[0] = ga * iE
    out[1] = (Ls * gl + m1 * gti) * iE
    out[2] = m2 * gti * iE
    h11 = Ls * Ls * hll + 2.0 * Ls * m1 * hli + m1 * m1 * hii
    if not ((mask & MATERIAL_BIT) != 0):
        h11 -= 2.0 * gti * m1 / y1
    out[3] = haa * iE
    out[4] = h11 * iE
    out[5] = m2 * m2 * hii * iE
    out[6] = (Ls * hal + m1 * hai) * iE
    out[7] = m2 * hai * iE
    out[8] = (Ls * m2 * hli + m1 * m2 * hii) * iE
    out[9] = a
    out[10] = l
    out[11] = ti


@njit(inline="always", **_opts)
def _h(w, i, j):
    """Entry (i, j) of the symmetric Hessian stored in w[3:9]."""
    if i == j:
        return w[3 + i]
    if i + j == 1:
        return w[6]
    if i + j == 2:
        return w[7]
    return w[8]


@njit(inline="always", **_opts)
def _free_system(w, free, nf, A, g):
    for a in range(nf):
        g[a] = w[free[a]]
        for b in range(nf):
            A[a, b] = _h(w, free[a], free[b])


@njit(**_opts)
def _solve_small(A, g, nf, d, M):
    """Solve A d = -g for nf <= 3 by Gaussian elimination with partial pivoting (A, g kept;
    M is a 3 x 4 workspace)."""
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


@njit(**_opts)
def _eig_min(A, nf):
    """(smallest eigenvalue, number of negative eigenvalues) of a symmetric nf x nf matrix."""
    if nf == 1:
        return A[0, 0], 1 if A[0, 0] < 0 else 0
    if nf == 2:
        tr = A[0, 0] + A[1, 1]
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[0, 1]
        disc = math.sqrt(max(0.25 * tr * tr - det, 0.0))
        lo, hi = 0.5 * tr - disc, 0.5 * tr + disc
        return lo, (1 if lo < 0 else 0) + (1 if hi < 0 else 0)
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
    y1 = w[10] / p[LS]
    if not (math.isfinite(y1) and y1 > 0.0):
        return np.inf, np.inf
    scale = 1.0 + (abs(p[R]) * w[10] + abs(p[K])) / (p[ES] * p[LS])
    twist_free = nf > 0 and free[nf - 1] == 2
    mx = 0.0
    s2 = 0.0
    for a in range(nf):
        j = free[a]
        v = w[j]
        if j == 0:
            v *= y1
        elif j == 1:
            v *= y1 * y1
            if twist_free:  # both free: check -l^2 dPi/dl itself, as the printed equation
                v = w[2] - v
        v /= scale
        if not math.isfinite(v):  # max() would silently drop a NaN
            return np.inf, np.inf
        mx = max(mx, abs(v))
        s2 += v * v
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
                 free, nf, w, w2, yt, A, g, d, full, M):
    """Damped Newton for one point, in place on y; returns (residual, iterations, finite)."""
    _fix(y, p, force_control, clamped, mask)
    _derivs(y[0], y[1], y[2], p, force_control, clamped, mask, w)
    r, r0 = _norms(w, p, free, nf)
    ok = math.isfinite(r)
    k = 0
    stall = 0
    while ok and r >= tol and k < max_iter and stall < 3 and nf > 0:
        _free_system(w, free, nf, A, g)
        _solve_small(A, g, nf, d, M)
        for a in range(3):
            full[a] = 0.0
        for a in range(nf):
            full[free[a]] = d[a]
        # Keep the step in the domain: |d alpha| <= 0.3, l > 0, |alpha| < pi/2.
        s = 1.0
        da, du, dw = full[0], full[1], full[2]
        if abs(da) > 0.3:
            s = min(s, 0.3 / abs(da))
        if du < -0.5 * y[1]:
            s = min(s, -0.5 * y[1] / du)
        lim = 0.5 * (abs(y[2]) + 0.1)
        if abs(dw) > lim:
            s = min(s, lim / abs(dw))
        room = (_HALF_PI - y[0]) if da > 0 else (y[0] + _HALF_PI)
        if abs(da) * s > 0.9 * room:
            s = 0.9 * room / abs(da)
        if not math.isfinite(s):
            ok = False
            break
        # Backtracking on the residual norm (saddles are equilibria too: no energy descent).
        t = s
        rt = r
        rt2 = r0
        for ls in range(7):
            for a in range(3):
                yt[a] = y[a] + t * full[a]
            _derivs(yt[0], yt[1], yt[2], p, force_control, clamped, mask, w2)
            rt, rt2 = _norms(w2, p, free, nf)
            if rt2 <= (1.0 - 1e-4 * t) * r0:
                break
            t *= 0.5
        # No decrease three times running: the point has stalled (no solution near).
        stall = 0 if rt2 < r0 else stall + 1
        for a in range(3):
            y[a] = yt[a]
        for a in range(14):
            w[a] = w2[a]
        r, r0 = rt, rt2
        k += 1
        if not math.isfinite(r):
            ok = False
    return (r if ok else np.inf), k, ok


@njit(inline="always", **_opts)
def _solve_store(i, y, p, force_control, clamped, mask, tol, max_iter,
                 free, nf, w, w2, yt, A, g, d, full, M, Y, res, its, conv, finite):
    """Solve point i from y and store its solution and outcome."""
    r, k, ok = _solve_point(y, p, force_control, clamped, mask, tol,
                            max_iter, free, nf, w, w2, yt, A, g, d, full, M)
    Y[0, i], Y[1, i], Y[2, i] = y[0], y[1], y[2]
    res[i] = r
    its[i] = k
    finite[i] = ok
    conv[i] = ok and r < tol


@njit(inline="always", **_opts)
def _newton_range(Y, PC, PV, VI, lo, hi, force_control, clamped, mask, tol, max_iter,
                  res, its, conv, finite):
    """Points lo .. hi - 1 of :func:`newton`, serially (everything below is inlined here: a
    call per point with array arguments costs more than the Newton step itself)."""
    free, nf = _free_set(force_control, clamped, mask)
    y, yt, w, w2 = np.empty(3), np.empty(3), np.empty(14), np.empty(14)
    A, g, d, full, M = np.empty((3, 3)), np.empty(3), np.zeros(3), np.zeros(3), np.empty((3, 4))
    p = PC.copy()  # one point's parameters: the constant ones once, the varying per point
    for i in range(lo, hi):
        _load(p, PV, VI, i)
        y[0], y[1], y[2] = Y[0, i], Y[1, i], Y[2, i]
        _solve_store(i, y, p, force_control, clamped, mask, tol, max_iter,
                     free, nf, w, w2, yt, A, g, d, full, M, Y, res, its, conv, finite)


@njit(parallel=True, **_opts)
def newton(Y, PC, PV, VI, force_control, clamped, mask, tol, max_iter,
           res, its, conv, finite):
    """Damped Newton for every point (columns of Y; parameters PC, PV, VI), in place on Y.

    res: final max-norm of the scaled gradient in the free directions; its: iterations;
    conv: residual below tol; finite: no NaN/inf met.
    """
    n = Y.shape[1]
    nchunk = min(n, 64)
    bs = (n + nchunk - 1) // max(nchunk, 1)
    for c in prange(nchunk):
        _newton_range(Y, PC, PV, VI, c * bs, min(n, (c + 1) * bs), force_control, clamped, mask,
                      tol, max_iter, res, its, conv, finite)


@njit(inline="always", **_opts)
def _newton_path(q, Y, PC, PV, VI, n_steps, force_control, clamped, mask, tol, max_iter,
                 res, its, conv, finite, X, GE, EIG, NEG):
    """Path q of :func:`newton_paths`, serially (everything below it inlined)."""
    free, nf = _free_set(force_control, clamped, mask)
    y, yt, w, w2 = np.empty(3), np.empty(3), np.empty(14), np.empty(14)
    A, g, d, full, M = np.empty((3, 3)), np.empty(3), np.zeros(3), np.zeros(3), np.empty((3, 4))
    prev_ok = False
    prev2_ok = False
    y1 = np.empty(3)
    p = PC.copy()
    for j in range(n_steps):
        i = q * n_steps + j
        _load(p, PV, VI, i)
        if not prev_ok:
            y[0], y[1], y[2] = Y[0, i], Y[1, i], Y[2, i]
        elif prev2_ok:
            # Secant predictor from the two previous solutions: on a smooth path one Newton
            # step then usually suffices.
            for a in range(3):
                t_ = y[a]
                y[a] = 2.0 * y[a] - y1[a]
                y1[a] = t_
        else:
            for a in range(3):
                y1[a] = y[a]
        _solve_store(i, y, p, force_control, clamped, mask, tol, max_iter,
                     free, nf, w, w2, yt, A, g, d, full, M, Y, res, its, conv, finite)
        prev2_ok = prev_ok and conv[i]
        prev_ok = conv[i]
        # w holds the derivatives at the final point: inspect it here, no second pass.
        X[0, i], X[1, i], X[2, i] = w[9], w[10], w[11]
        GE[0, i], GE[1, i] = w[12], w[13]
        EIG[i], NEG[i] = _inspect_w(w, free, nf, A, g)


@njit(parallel=True, **_opts)
def newton_paths(Y, PC, PV, VI, n_steps, force_control, clamped, mask, tol, max_iter,
                 res, its, conv, finite, X, GE, EIG, NEG):
    """Newton along paths: points i*n_steps .. i*n_steps + n_steps - 1 form path i, solved in
    order, each started from its predecessor's solution when that converged (else from its own
    column of Y). Parallel over paths. Also returns, at each final point, what :func:`inspect`
    gives (helix variables, elastic gradient, smallest eigenvalue and negative count)."""
    n_paths = Y.shape[1] // n_steps
    for q in prange(n_paths):
        _newton_path(q, Y, PC, PV, VI, n_steps, force_control, clamped, mask, tol,
                     max_iter, res, its, conv, finite, X, GE, EIG, NEG)


@njit(inline="always", **_opts)
def _inspect_w(w, free, nf, A, g):
    """(smallest eigenvalue, negative count) of the scaled Hessian in w, free directions."""
    if nf == 0:
        return np.inf, 0
    _free_system(w, free, nf, A, g)
    for a in range(nf):
        for b in range(nf):
            if not math.isfinite(A[a, b]):
                return -np.inf, 3
    return _eig_min(A, nf)


@njit(inline="always", **_opts)
def _inspect_range(Y, PC, PV, VI, lo, hi, force_control, clamped, mask, X, GE, EIG, NEG):
    free, nf = _free_set(force_control, clamped, mask)
    w = np.empty(14)
    A = np.empty((3, 3))
    g = np.empty(3)
    p = PC.copy()
    for i in range(lo, hi):
        _load(p, PV, VI, i)
        _derivs(Y[0, i], Y[1, i], Y[2, i], p, force_control, clamped, mask, w)
        X[0, i], X[1, i], X[2, i] = w[9], w[10], w[11]
        GE[0, i], GE[1, i] = w[12], w[13]
        EIG[i], NEG[i] = _inspect_w(w, free, nf, A, g)


@njit(parallel=True, **_opts)
def inspect(Y, PC, PV, VI, force_control, clamped, mask, X, GE, EIG, NEG):
    """Helix variables X (3, n), elastic gradient GE (2, n) = (dU/dalpha, dU/dl), smallest
    eigenvalue EIG and negative count NEG of the scaled Hessian in the free directions."""
    n = Y.shape[1]
    nchunk = min(n, 64)
    bs = (n + nchunk - 1) // max(nchunk, 1)
    for c in prange(nchunk):
        _inspect_range(Y, PC, PV, VI, c * bs, min(n, (c + 1) * bs), force_control, clamped, mask,
                       X, GE, EIG, NEG)


@njit(**_opts)
def derivatives(Y, PC, PV, VI, force_control, clamped, mask):
    """The 14 per-point quantities of ``_derivs`` for every column of Y (for tests and tools)."""
    n = Y.shape[1]
    W = np.empty((14, n))
    w = np.empty(14)
    p = PC.copy()
    for i in range(n):
        _load(p, PV, VI, i)
        _derivs(Y[0, i], Y[1, i], Y[2, i], p, force_control, clamped, mask, w)
        W[:, i] = w
    return W
