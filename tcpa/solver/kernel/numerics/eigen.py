"""The smallest eigenvalue of the free Hessian and the number of negative ones: the stability of
an equilibrium (a minimum of the energy in the free directions when every eigenvalue is
positive)."""

import math

import numpy as np
from numba import njit

from tcpa.solver.kernel.numerics.jit import INNER
from tcpa.solver.kernel.numerics.linalg import free_system


@njit(forceinline=True, **INNER)
def eig_min(A, nf):
    """(smallest eigenvalue, number of negative eigenvalues) of a symmetric nf x nf matrix, nf = 1
    or 2 (3: :func:`eig3`)."""
    if nf == 1:
        return A[0, 0], 1 if A[0, 0] < 0 else 0
    tr = A[0, 0] + A[1, 1]
    det = A[0, 0] * A[1, 1] - A[0, 1] * A[0, 1]
    disc = math.sqrt(max(0.25 * tr * tr - det, 0.0))
    lo, hi = 0.5 * tr - disc, 0.5 * tr + disc
    return lo, (1 if lo < 0 else 0) + (1 if hi < 0 else 0)


@njit(forceinline=True, **INNER)
def eig3(a00, a01, a02, a11, a12, a22, hint, pred, margin):
    """(smallest eigenvalue, number of negative eigenvalues) of the symmetric 3x3 matrix of these
    entries; ``hint``: the smallest eigenvalue of a path's previous point, ``pred``: an
    extrapolation of the path's to this point, ``margin``: how far it may be off (NaN where there
    are none).

    The smallest root of the characteristic cubic f(x) = det(x I - A) = x^3 - c2 x^2 + c1 x - c0
    by Newton from a point certified below it: left of the smallest root f is negative, increasing
    and concave, so the iterates rise to it without overshooting, quadratically at a simple root.
    Near a double root (slow) the closed form below takes over. The start: ``pred - margin`` (on
    a smooth path then one step), else 1 % below ``hint`` (three or four), else Gershgorin's lower
    bound (about six)."""
    c2 = a00 + a11 + a22
    c1 = (a00 * a11 - a01 * a01) + (a00 * a22 - a02 * a02) + (a11 * a22 - a12 * a12)
    c0 = a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02) + a02 * (a01 * a12 - a11 * a02)
    sc = abs(a00) + abs(a11) + abs(a22) + abs(a01) + abs(a02) + abs(a12)
    x = f = np.nan  # the start and f there
    if math.isfinite(hint):
        near = pred - margin - 1e-12 * abs(hint) - 1e-15 * sc
        for x0 in (near, hint - 1e-2 * abs(hint) - 1e-6 * sc):
            # Below every eigenvalue: A - x0 I positive definite, by Sylvester's criterion (its
            # leading minors a00 - x0, the 2x2 one and det(A - x0 I) = -f(x0) positive).
            d1 = a00 - x0
            f0 = ((x0 - c2) * x0 + c1) * x0 - c0
            if d1 > 0.0 and d1 * (a11 - x0) - a01 * a01 > 0.0 and f0 < 0.0:
                x, f = x0, f0
                break
    if math.isnan(x):
        x = min(a00 - abs(a01) - abs(a02), min(a11 - abs(a01) - abs(a12), a22 - abs(a02) - abs(a12)))
        f = ((x - c2) * x + c1) * x - c0
    # Newton until the error left, at most |f''| / (2 f') (2 dx)^2 from the left (f'' = 6 x - 2 c2
    # is largest in magnitude at the iterate), is below 1e-15 of the matrix scale. (f at the start
    # is the certificate's, then evaluated after each step.)
    done = False
    for _ in range(8):
        fp = (3.0 * x - 2.0 * c2) * x + c1
        if not (f < 0.0 and fp > 0.0):
            done = f >= 0.0  # at the root (to rounding), or not finite
            break
        dx = -f / fp
        curv = abs(3.0 * x - c2)
        x += dx
        if 4.0 * curv * dx * dx <= 1e-15 * sc * fp:
            done = True
            break
        f = ((x - c2) * x + c1) * x - c0
    if done and math.isfinite(x):
        sm = c2 - x  # the other two eigenvalues: their sum and product
        pr = c1 - x * sm
        n12 = (1 if pr < 0.0 else (2 if sm < 0.0 else 0)) if pr != 0.0 else (1 if sm < 0.0 else 0)
        return x, (1 if x < 0.0 else 0) + n12
    p1 = a01 * a01 + a02 * a02 + a12 * a12
    q = c2 / 3.0
    if p1 == 0.0:
        e0, e1, e2 = a00, a11, a22
    else:
        p2 = (a00 - q) ** 2 + (a11 - q) ** 2 + (a22 - q) ** 2 + 2.0 * p1
        pp = math.sqrt(p2 / 6.0)
        b00, b11, b22 = (a00 - q) / pp, (a11 - q) / pp, (a22 - q) / pp
        b01, b02, b12 = a01 / pp, a02 / pp, a12 / pp
        detb = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02)
        r = min(max(0.5 * detb, -1.0), 1.0)
        phi = math.acos(r) / 3.0
        e0 = q + 2.0 * pp * math.cos(phi)
        e2 = q + 2.0 * pp * math.cos(phi + 2.0 * math.pi / 3.0)
        e1 = 3.0 * q - e0 - e2
    lo = min(e0, min(e1, e2))
    neg = (1 if e0 < 0 else 0) + (1 if e1 < 0 else 0) + (1 if e2 < 0 else 0)
    return lo, neg


@njit(forceinline=True, **INNER)
def inspect_w(w, free, nf, A, g, from_prev, run, eigs, lam, q, imu):
    """(smallest eigenvalue, negative count) of the scaled Hessian in w, free directions. On a
    path (``from_prev``, ``run`` converged points before) the 3x3 solve starts from the smallest
    eigenvalues ``eigs`` of the previous three points, extrapolated with the predictor's weights
    ``lam, q, imu`` (:func:`tcpa.solver.kernel.numerics.predictor.block_weights`), less a margin:
    half the quadratic term, else a quarter of the linear one (:func:`eig3`)."""
    if nf == 0:
        return np.inf, 0
    if not math.isfinite(w[3] + w[4] + w[5] + w[6] + w[7] + w[8]):
        return -np.inf, 3
    if nf == 3:  # the free system is the whole Hessian: its entries from w (registers)
        hint = eigs[0] if from_prev else np.nan
        pred = margin = np.nan
        if from_prev and run >= 2:  # the solutions' predictor on the eigenvalues
            d1 = eigs[0] - eigs[1]
            dq = q * (d1 - (eigs[1] - eigs[2]) * imu) if run >= 3 else 0.0
            pred = eigs[0] + lam * d1 + dq
            margin = 0.5 * abs(dq) if dq != 0.0 else 0.25 * abs(lam * d1)
        return eig3(w[3], w[6], w[7], w[4], w[8], w[5], hint, pred, margin)
    free_system(w, free, nf, A, g)
    return eig_min(A, nf)
