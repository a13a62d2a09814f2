"""The kernel's stability output: the smallest eigenvalue of the scaled Hessian in the free
directions and the number of negative ones, on load paths (where each point's eigen-solve starts
from the path's previous eigenvalues) and on independent points (from Gershgorin's bound),
against numpy's ``eigvalsh`` of the kernel's own Hessian at the iterate it returned."""

import numpy as np
import pytest

from tcpa.benchmark.bench import SCENES as BENCH_SCENES
from tcpa.physics.model import build_model
from tcpa.solver.grid import controlled, input_shape, pack_grid, prepare_grid
from tcpa.solver.problem import Problem, run_kernel
from tcpa.solver.status import Status

SCENES = {
    # free end, the 3x3 system of (alpha, l, twist), one negative eigenvalue (the benchmark's)
    "B2 free": BENCH_SCENES["B2 free"],
    # clamped end, the 2x2 system of (alpha, l)
    "C2 clamped": BENCH_SCENES["C2 clamped"],
    "clamped": {},
    # locked internal twist on a free end: (alpha, l)
    "material frame": {"model.bending_frame": "material", "boundary.torsion": "free", "boundary.torque": 1e-5},
}


def _solve(sc, T, F, warm: bool):
    model = controlled(build_model(sc), F, None)
    p = Problem(model)
    shape = input_shape(sc, T, F, None, None, None, None)
    g = prepare_grid(model, T, F, None, None, None, None, None, shape, 1 if warm else None)
    b = g.batch()
    out = run_kernel(p, pack_grid(p, g), g.n, g.S, warm, 1e-10, 50, y=p.start(b))
    return p, b, out


@pytest.mark.parametrize("name", list(SCENES))
@pytest.mark.parametrize("warm", [True, False])
def test_min_eigenvalue_and_negative_count_are_numpys(dma, name, warm):
    sc = dma.with_values(SCENES[name])
    T = np.linspace(25.0, 62.0, 3)[:, None]
    # Uneven steps along the paths (denser near 0 N, a held load at the end): the path's
    # eigenvalue predictor meets step ratios other than 1 and a zero step.
    F = np.concatenate([2.0 * np.linspace(0.0, 1.0, 120) ** 2, [2.0, 2.0]])[None, :]
    p, b, out = _solve(sc, T, F, warm)
    ok = (out.status == Status.CONVERGED) | (out.status == Status.FOLD)
    assert ok.all()
    _, H, _, _ = p.derivatives(out.Y, b)
    fr = list(p.free)
    Hf = np.moveaxis(H[np.ix_(fr, fr)], -1, 0)[ok]
    ev = np.linalg.eigvalsh(Hf)
    scale = np.abs(Hf).sum(axis=(1, 2))
    # Both are exact to rounding of the Hessian's entries: 1e-13 of their magnitude.
    err = np.abs(out.min_eig[ok] - ev[:, 0]) / scale
    assert err.max() < 1e-13, (name, warm, err.max())
    np.testing.assert_array_equal(out.neg[ok], (ev < 0).sum(axis=1))


def _random_symmetric(rng, n):
    """n random symmetric 3x3 matrices with eigenvalues of mixed sign and a tenth of them with a
    (nearly) double smallest eigenvalue."""
    Q, _ = np.linalg.qr(rng.standard_normal((n, 3, 3)))
    lam = np.sort(rng.uniform(-2.0, 2.0, (n, 3)), axis=1)
    lam[: n // 10, 1] = lam[: n // 10, 0] * (1.0 + 1e-9 * rng.standard_normal(n // 10))
    return np.einsum("nij,nj,nkj->nik", Q, lam, Q), lam


@pytest.mark.parametrize("start", ["close", "above", "far below", "no path"])
def test_3x3_eigen_solve_from_any_start_is_numpys(start):
    # The start from a path's previous eigenvalues is only taken where it is certified below the
    # smallest eigenvalue; a hint above it, or far off, must not change the answer.
    from numba import njit

    from tcpa.solver.kernel.numerics import eigen

    @njit
    def eig3(a00, a01, a02, a11, a12, a22, hint, pred, margin):  # (eigen.eig3 has no Python wrapper)
        return eigen.eig3(a00, a01, a02, a11, a12, a22, hint, pred, margin)

    rng = np.random.default_rng(7)
    A, lam = _random_symmetric(rng, 400)
    ref = np.linalg.eigvalsh(A)
    for i in range(A.shape[0]):
        e = ref[i, 0]
        hint, pred, margin = {  # the previous point's eigenvalue, an extrapolation, its margin
            "close": (e + 1e-6, e + 1e-9, 2e-9),  # as on a path: the extrapolation a little off
            "above": (e + 0.1, e + 0.05, 1e-3),  # the path's eigenvalue has jumped down
            "far below": (e - 50.0, e - 49.0, 0.5),
            "no path": (np.nan, np.nan, np.nan),
        }[start]
        a = A[i]
        x, neg = eig3(a[0, 0], a[0, 1], a[0, 2], a[1, 1], a[1, 2], a[2, 2], hint, pred, margin)
        # A simple root to 1e-12 of the matrix scale; a nearly double one only to about the square
        # root of the rounding of the characteristic cubic (as the closed form), 1e-7.
        tol = 1e-7 if i < A.shape[0] // 10 else 1e-12
        assert abs(x - e) <= tol * np.abs(a).sum(), (i, x, e)
        assert neg == (ref[i] < 0).sum() or np.min(np.abs(ref[i])) < 1e-12, (i, neg, ref[i])
