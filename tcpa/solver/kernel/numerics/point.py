"""One point of the kernel: its parameter vector, the chain rule from the strains to the helix
variables and the scaling to the solver's coordinates, the balance norms that judge
convergence, and its outputs.

The parameter vector ``p`` of a point holds the rows of the kernel's layout, the core rows of
:data:`tcpa.solver.kernel.numerics.constants.CORE` first; ``ILS`` and ``IES`` are set per point
by :func:`derived`.
"""

import math

import numpy as np
from numba import njit

from tcpa.solver.kernel.numerics.constants import (
    A0,
    AFIX,
    ES,
    IES,
    ILS,
    LINK,
    LOCK_BIT,
    LS,
    S_CONVERGED,
    S_FOLD,
    STABLE_EPS,
    T00,
    K,
    R,
)
from tcpa.solver.kernel.numerics.jit import INNER


@njit(forceinline=True, **INNER)
def params(PC):
    """A point's parameter vector: a copy of the constant rows (the others are loaded per group,
    step or point)."""
    p = np.empty(PC.shape[0])
    for k in range(PC.shape[0]):  # (a loop: a slice assignment compiles to far more code)
        p[k] = PC[k]
    return p


@njit(forceinline=True, **INNER)
def derived(p):
    """Set the derived rows once per point (divisions taken out of every evaluation)."""
    p[ILS] = 1.0 / p[LS]
    p[IES] = 1.0 / p[ES]


@njit(forceinline=True, **INNER)
def load(p, PV, VI, i):
    """Point i's varying parameters into p (rows VI of the full parameter vector)."""
    for k in range(VI.shape[0]):
        p[VI[k]] = PV[k, i]


@njit(forceinline=True, **INNER)
def fix(y, p, force_control, clamped, mask):
    """Set the coordinates the boundary conditions fix: alpha under displacement control, the
    link on a clamped end (and l with it when the internal twist is locked)."""
    if not force_control:
        y[0] = p[AFIX]
    if clamped:
        y[2] = p[LINK] * p[LS]
        if (mask & LOCK_BIT) != 0:
            y[1] = 1.0 / ((p[LINK] - p[T00]) * p[LS])


@njit(forceinline=True, **INNER)
def chain(c, s, il, gk, gt, gi, hkk, htt, hii, hkt, hki, hti):
    """Gradient (3) and Hessian (aa, ll, ii, al, ai, li) of the elastic energy in
    x = (alpha, l, tau_i), from cos(alpha), sin(alpha), 1/l and the energy's derivatives in
    q = (kappa, tau, tau_i) (``kappa = cos(alpha)/l``, ``tau = tau_i + sin(alpha)/l``)."""
    il2 = il * il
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
    return ga, gl, gti, haa, hll, hii_x, hal, hai, hli


@njit(forceinline=True, **INNER)
def scaled(ga, gl, gti, haa, hll, hii, hal, hai, hli, iy1, p, mask):
    """The gradient and Hessian in x = (alpha, l, tau_i) as the scaled gradient (3) and Hessian
    (00, 11, 22, 01, 02, 12) in y = (alpha, l/l_0, lambda l_0), ``lambda = tau_i + 1/l`` (with
    the internal twist locked, y2 does not enter), divided by the energy scale."""
    Ls = p[LS]
    iLs = p[ILS]
    locked = (mask & LOCK_BIT) != 0
    if locked:
        m1 = 0.0
        m2 = 0.0
    else:
        m1 = iLs * iy1 * iy1
        m2 = iLs
    iE = p[IES]
    h11 = Ls * Ls * hll + 2.0 * Ls * m1 * hli + m1 * m1 * hii
    if not locked:
        h11 -= 2.0 * gti * m1 * iy1
    return (
        ga * iE,
        (Ls * gl + m1 * gti) * iE,
        m2 * gti * iE,
        haa * iE,
        h11 * iE,
        m2 * m2 * hii * iE,
        (Ls * hal + m1 * hai) * iE,
        m2 * hai * iE,
        (Ls * m2 * hli + m1 * m2 * hii) * iE,
    )


@njit(forceinline=True, **INNER)
def norms(w, p, free, nf, mask):
    """(residual, merit) at the point of ``w``.

    The residual is the largest balance equation of the specification (section 3) that the
    boundary conditions leave free, each measured on its own terms: the equation [N m] over the
    sum of the magnitudes of its terms plus the elastic moment scale (rigidities)/l_0, e.g.
    ``|T cos a - M sin a - R l cos a| / (|T cos a| + |M sin a| + |R l cos a| + (B + C)/l_0)``. It
    judges convergence (``result.residual``) and is what :mod:`tcpa.testing.reference` computes
    from the printed equations. On a clamped end (normal frame) the equation is the twist
    equation minus the length equation (the reaction torque cancels).

    The merit, for the line search, is the 2-norm of the same equations over the scene's moment
    scale ``(B + C)/l_0 + |R| l + |K|``, from the solver's scaled gradient ``w[0:3]``
    (``l dPi/dalpha = g0 l/l_0``, ``dPi/dtau_i + l^2 dPi/dl = g1 (l/l_0)^2``, ``dPi/dtau_i = g2``):
    a coil that runs off to ``l >> l_0`` does not look converged because its gradient falls like
    ``1/l^2``."""
    y1 = w[10] * p[ILS]
    if not (math.isfinite(y1) and y1 > 0.0):
        return np.inf, np.inf
    iscale = 1.0 / (1.0 + (abs(p[R]) * w[10] + abs(p[K])) * p[IES] * p[ILS])
    f0 = nf > 0 and free[0] == 0
    f2 = nf > 0 and free[nf - 1] == 2
    f1 = nf - (1 if f0 else 0) - (1 if f2 else 0) > 0
    l, c, s, M, T, tc = w[10], w[14], w[15], w[16], w[17], w[18]
    mel = p[ES] * p[LS]  # the elastic moment scale (rigidities)/l_0 [N m]
    Tc, Ms, Ts, Mc = T * c, M * s, T * s, M * c
    mx = 0.0
    s2 = 0.0
    if f0:  # l dPi/dalpha = T cos a - M sin a - R l cos a
        Rlc = p[R] * l * c
        mx = abs(Tc - Ms - Rlc) / (abs(Tc) + abs(Ms) + abs(Rlc) + mel)
        v = w[0] * y1 * iscale
        s2 = v * v
    if f1:
        if f2 or ((mask & LOCK_BIT) != 0):  # -l^2 dPi/dl = T sin a + M cos a - K
            e = abs(Ts + Mc - p[K]) / (abs(Ts) + abs(Mc) + abs(p[K]) + mel)
        else:  # clamped: dPi/dtau_i + l^2 dPi/dl = T + tc - T sin a - M cos a
            e = abs(T + tc - Ts - Mc) / (abs(T) + abs(tc) + abs(Ts) + abs(Mc) + mel)
        mx = max(mx, e)
        v = w[1] * y1 * y1
        if f2:
            v = w[2] - v
        v *= iscale
        s2 += v * v
    if f2:  # dPi/dtau_i = T + tc - K
        mx = max(mx, abs(T + tc - p[K]) / (abs(T) + abs(tc) + abs(p[K]) + mel))
        v = w[2] * iscale
        s2 += v * v
    if not (math.isfinite(s2) and math.isfinite(mx)):  # max() would silently drop a NaN
        return np.inf, np.inf
    return mx, math.sqrt(s2)


@njit(forceinline=True, **INNER)
def gauge(p, ga, g_last, isg):
    """The gauge helix angle of the strain output and 1 / its sine (NaN ``ga``: the as-made
    alpha_0), the sine computed again only when the angle changed (it is one per group,
    mostly)."""
    g0 = p[A0] if math.isnan(ga) else ga
    if g0 != g_last:
        return g0, 1.0 / math.sin(g0)
    return g_last, isg


@njit(forceinline=True, **INNER)
def store(i, st, r, k, neg, eig, w, p, force_control, clamped, isg, ALPHA, L, TI, TQ, FO, SN, RES, ITS, ST, EIG,
          NEG, STABLE):  # fmt: skip
    """Point i's outputs (NaN where it did not converge)."""
    ST[i] = st
    ITS[i] = k
    NEG[i] = neg
    if st == S_CONVERGED or st == S_FOLD:
        a_, l_ = w[9], w[10]
        ALPHA[i], L[i], TI[i] = a_, l_, w[11]
        RES[i] = r
        EIG[i] = eig
        STABLE[i] = eig > STABLE_EPS
        # Reactions: the end torque -l^2 dU/dl on a clamped end (else the load), the axial
        # force dU/dalpha / cos(alpha) under displacement control (else the load).
        TQ[i] = -l_ * l_ * w[13] if clamped else p[K]
        FO[i] = w[12] / w[14] if not force_control else p[R]
        SN[i] = w[15] * isg - 1.0 if force_control else np.nan
    else:
        ALPHA[i] = L[i] = TI[i] = TQ[i] = FO[i] = SN[i] = EIG[i] = np.nan
        RES[i] = r  # the final residual, kept for a homotopy step (the result shows +inf)
        STABLE[i] = False


@njit(forceinline=True, **INNER)
def store_decided(i, st, ALPHA, L, TI, TQ, FO, SN, RES, ITS, ST, EIG, NEG, STABLE):
    """Point i's outputs when its status was decided before the solve (non-finite input, ...)."""
    ST[i] = st
    ALPHA[i] = L[i] = TI[i] = TQ[i] = FO[i] = SN[i] = EIG[i] = np.nan
    RES[i] = np.inf
    ITS[i] = 0
    NEG[i] = 0
    STABLE[i] = False
