"""The free directions of a boundary condition and the Newton step in them.

The derivatives ``w`` of a point (a tuple: the scaled gradient ``w[0:3]`` and Hessian ``w[3:9]``
in the order 00, 11, 22, 01, 02, 12) are in the three scaled coordinates
``y = (alpha, l/l_0, lambda l_0)``; a boundary condition fixes some of them, and the step is
taken in the others: force control frees ``alpha``, a free end frees the link, and ``l`` is
free unless the internal twist is locked and the end clamped.
"""

import numpy as np
from numba import njit

from tcpa.solver.kernel.numerics.constants import LOCK_BIT, SINGULAR
from tcpa.solver.kernel.numerics.jit import INNER, OPTS


@njit(forceinline=True, **OPTS)
def free_set(force_control, clamped, mask):
    """The free coordinates (an int64 array of 3, the first ``nf`` used) and their number."""
    free = np.empty(3, dtype=np.int64)
    nf = 0
    if force_control:
        free[nf] = 0
        nf += 1
    if not (((mask & LOCK_BIT) != 0) and clamped):
        free[nf] = 1
        nf += 1
    if not ((mask & LOCK_BIT) != 0) and not clamped:
        free[nf] = 2
        nf += 1
    return free, nf


@njit(forceinline=True, **INNER)
def free_system(w, free, nf, A, g):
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


@njit(forceinline=True, **INNER)
def newton_step(w, free, nf, A, g, d, full, M):
    """The Newton step (d alpha, d y1, d y2) from the derivatives w, zero in fixed directions:
    by cofactors from w directly when the free Hessian is well away from singular, else by
    :func:`solve_pivoted` (A, g, d, full, M are its workspace)."""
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
        if abs(det) > SINGULAR * sc * sc * sc:
            idet = -1.0 / det
            g0, g1, g2 = w[0], w[1], w[2]
            return (
                (c00 * g0 + c01 * g1 + c02 * g2) * idet,
                (c01 * g0 + c11 * g1 + c12 * g2) * idet,
                (c02 * g0 + c12 * g1 + c22 * g2) * idet,
            )
    elif nf == 2:
        first = free[0] == 0  # (alpha, l) free, else (l, twist)
        a, b, c = (w[3], w[6], w[4]) if first else (w[4], w[8], w[5])
        g0, g1 = (w[0], w[1]) if first else (w[1], w[2])
        det = a * c - b * b
        sc = max(abs(a), max(abs(b), abs(c)))
        if abs(det) > SINGULAR * sc * sc:
            idet = 1.0 / det
            e0 = -(c * g0 - b * g1) * idet
            e1 = -(a * g1 - b * g0) * idet
            return (e0, e1, 0.0) if first else (0.0, e0, e1)
    elif nf == 1:
        if free[0] == 0 and w[3] != 0.0:
            return -w[0] / w[3], 0.0, 0.0
        if free[0] == 1 and w[4] != 0.0:
            return 0.0, -w[1] / w[4], 0.0
    free_system(w, free, nf, A, g)
    solve_pivoted(A, g, nf, d, M)
    full[0] = full[1] = full[2] = 0.0
    for a in range(nf):
        full[free[a]] = d[a]
    return full[0], full[1], full[2]


@njit(**INNER)
def solve_pivoted(A, g, nf, d, M):
    """Solve A d = -g for nf <= 3 by Gaussian elimination with partial pivoting (A, g kept;
    M is a 3 x 4 workspace): the step where the free Hessian is nearly singular. A pivot below
    1e-14 of the matrix scale is shifted to that size (a singular direction gets a large, finite
    step that the line search then limits)."""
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
