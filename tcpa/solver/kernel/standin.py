"""A stand-in for the generated derivatives: the isotropic rod, derived by hand.

The driver (:mod:`tcpa.solver.kernel.driver`) calls ``_derivs``, which every kernel generates
from its effects. Imported on its own, the driver calls :func:`derivs` here instead: bending
``1/2 B (kappa - kappa_p)^2``, one-phase torsion ``1/2 C (tau - tau_0)^2`` and the work of the
end loads, written out, with the parameter rows :data:`ROWS` after the core rows. Its tests
compare the driver's solutions with the closed forms of the isotropic rod (the specification,
section 9).
"""

import math

from numba import njit

from tcpa.solver.kernel.numerics.constants import CORE, ILS, LOCK_BIT, LS, T00, K, R
from tcpa.solver.kernel.numerics.jit import INNER
from tcpa.solver.kernel.numerics.point import chain, scaled

#: The rows this stand-in reads, after the core rows: B [N m^2], kappa_p [1/m], C [N m^2],
#: tau_0 [rad/m].
ROWS = ("B", "kappa_p", "C", "tau_0")
LAYOUT = CORE + ROWS
ROW_B, ROW_KP, ROW_C, ROW_T0 = (LAYOUT.index(n) for n in ROWS)


@njit(forceinline=True, **INNER)
def derivs(y0, y1, y2, p, force_control, clamped, mask):
    """The derivatives of a point in the order of the generated ``_derivs``: the scaled gradient
    and Hessian in y, the helix x, the elastic (dU/dalpha, dU/dl), cos and sin of alpha, and the
    couples M, T and dU/dtau_i [N m]."""
    Ls = p[LS]
    iLs = p[ILS]
    a = y0
    l = Ls * y1
    iy1 = 1.0 / y1
    il = iLs * iy1
    if (mask & LOCK_BIT) != 0:
        ti = p[T00]
    else:
        ti = y2 * iLs - il
    c, s = math.cos(a), math.sin(a)
    gk = p[ROW_B] * (c * il - p[ROW_KP])
    gt = p[ROW_C] * (ti + s * il - p[ROW_T0])
    ga, gl, gti, haa, hll, hii, hal, hai, hli = chain(c, s, il, gk, gt, 0.0, p[ROW_B], p[ROW_C], 0.0, 0.0, 0.0, 0.0)
    ge_a, ge_l = ga, gl
    if force_control:  # W_R = R (sin alpha_0 - sin alpha)
        ga += -c * p[R]
        haa += p[R] * s
    if not clamped:  # W_K = -K (tau_i + 1/l - ...)
        gl += il * il * p[K]
        gti += -p[K]
        hll += -2.0 * il * il * il * p[K]
    w0, w1, w2, w3, w4, w5, w6, w7, w8 = scaled(ga, gl, gti, haa, hll, hii, hal, hai, hli, iy1, p, mask)
    return (w0, w1, w2, w3, w4, w5, w6, w7, w8, a, l, ti, ge_a, ge_l, c, s, gk, gt, 0.0)
