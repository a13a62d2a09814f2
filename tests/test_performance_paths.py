"""The fast paths of the solver and the fits give the same answers as the plain computations:
parameters held per group, per step or per point; outputs back in the inputs' layout for any
path axis; the kernel's status counts; the scipy baseline's equations against the
kernel's derivatives; fits on large data (distinct loads as one path, duplicated rows)."""

import math

import numpy as np
import pytest
from conftest import SHARED_DATA

from tcpa.benchmark.baseline import ScipyLoop
from tcpa.fitting.objective import Objective, path_equilibrium
from tcpa.io.data import read_tensile_csv
from tcpa.physics.model import build_model
from tcpa.solver import Status, equilibrium
from tcpa.solver.grid import prepare
from tcpa.solver.problem import Problem
from tcpa.solver.status import N_STATUS

FIELDS = (
    "alpha",
    "l",
    "tau_i",
    "torque",
    "force",
    "strain",
    "temperature",
    "converged",
    "residual",
    "stable",
    "min_eigenvalue",
    "status",
)


def _same(r, ref, idx=(), rtol=0.0):
    for f in FIELDS:
        a, b = getattr(r, f)[idx], getattr(ref, f)
        if rtol:
            np.testing.assert_allclose(a, b, rtol=rtol, atol=0, err_msg=f)
        else:
            np.testing.assert_array_equal(a, b, err_msg=f)


@pytest.mark.parametrize(
    "over",
    [
        {},
        {
            "boundary.torsion": "free",
            "model.coupling": 2,
            "coupling.B_C2": 1e-8,
            "coupling.tau_i2": 20.0,
            "coupling.B_C1": 2e-4,
        },
    ],
)
def test_rows_per_group_step_and_point_equal_single_points(dma, over):
    # Temperature per group (3, 1), force per step (1, 4), torque per point (3, 4): each point
    # solved alone (scalar inputs: one constant row each) gives bit for bit the same answer.
    sc = dma.with_values(over)
    T = np.array([25.0, 40.0, 62.0])[:, None]
    F = np.array([0.1, 0.5, 1.0, 1.5])[None, :]
    K = np.linspace(1e-5, 3e-5, 12).reshape(3, 4)
    r = equilibrium(sc, T, force=F, torque=K)
    assert r.converged.all()
    for i in range(3):
        for j in range(4):
            one = equilibrium(sc, float(T[i, 0]), force=float(F[0, j]), torque=float(K[i, j]))
            _same(r, one, (i, j))


def test_path_axis_not_last_returns_the_inputs_layout(dma):
    # Paths along axis 0 of a (6, 3) grid: the same as paths along axis 1 of the transpose.
    T = np.array([25.0, 45.0, 62.0])
    F = np.linspace(0.0, 2.0, 6)
    a = equilibrium(dma, T[None, :], force=F[:, None], path_axis=0)
    b = equilibrium(dma, T[:, None], force=F[None, :], path_axis=1)
    assert a.alpha.shape == (6, 3)
    for f in FIELDS + ("iterations",):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f).T, err_msg=f)


def test_kernel_status_counts_agree_with_the_statuses(dma):
    # Non-finite inputs, a limit point along each path and continuation retries all change the
    # statuses after the kernel: the counts it keeps must follow.
    from tcpa.physics.model import build_model
    from tcpa.solver.continuation import fall_back
    from tcpa.solver.grid import pack_grid, pre_status, prepare_grid
    from tcpa.solver.problem import run_kernel

    m = build_model(dma)
    p = Problem(m)
    T = np.array([25.0, np.nan, 62.0])[:, None]
    F = np.linspace(-1.0, 60.0, 40)[None, :]
    g = prepare_grid(m, T, F, None, None, None, None, None, (3, 40), 1)
    pre = pre_status(m, p, g, None)
    o = run_kernel(p, pack_grid(p, g), g.n, g.S, True, 1e-10, 50, pre=pre)
    np.testing.assert_array_equal(o.status_counts(), np.bincount(o.status, minlength=N_STATUS))
    fall_back(p, g, o, pre, True, 1e-10, 50, math.nan)
    np.testing.assert_array_equal(o.status_counts(), np.bincount(o.status, minlength=N_STATUS))
    assert o.status_counts()[Status.NONFINITE_INPUT] == 40


@pytest.mark.parametrize(
    "over",
    [
        {},
        {"boundary.torsion": "free", "boundary.torque": 2e-5},
        {"boundary.axial": "displacement"},
        {"model.torsion": "C", "model.coupling": 2, "coupling.B_C2": 1e-8},
        {"model.bending_frame": "material", "boundary.torsion": "free", "boundary.torque": 1e-5},
    ],
)
def test_scipy_baseline_equations_are_the_kernels_gradient_and_hessian(dma, over):
    # The baseline's equations and Jacobian are written out separately (plain Python chain rule
    # from the effects' formulas); at random helices they equal the kernel's derivatives.
    sc = dma.with_values(over)
    m = build_model(sc)
    loop = ScipyLoop(m)
    p = loop.problem
    rng = np.random.default_rng(1)
    n = 20
    T = rng.uniform(25, 62, n)
    load = rng.uniform(0.1, 1.5, n) if p.force_control else rng.uniform(0.0, 0.05, n)
    _, b, _, _ = prepare(m, T, load if p.force_control else None, None if p.force_control else load, None, None, None)
    P = p.matrix(b).full()
    y = p.start(b) * (1 + 0.05 * rng.standard_normal((3, n)))
    y[0] = rng.uniform(0.2, 0.6, n)
    g_k, H_k, _, _ = p.derivatives(y, b)
    fr = list(p.free)
    for i in range(n):
        fx = loop._fixed(P[:, i].tolist())
        yy = np.array(fx[0])
        yy[fr] = y[fr, i]
        g_k_i, H_k_i, _, _ = p.derivatives(yy[:, None], b.take(np.array([i])))
        g, H = loop._grad_hess(yy[fr], fx)
        np.testing.assert_allclose(g, g_k_i[fr, 0], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(H, H_k_i[np.ix_(fr, fr)][..., 0], rtol=1e-9, atol=1e-12)


def test_scipy_baseline_solves_to_the_kernels_equilibria(dma):
    sc = dma.with_values({"model.coupling": 2, "coupling.B_C2": 1e-8, "coupling.tau_i2": 20.0})
    loop = ScipyLoop(build_model(sc))
    T, F = np.full(30, 40.0), np.linspace(0.0, 2.0, 30)
    r = equilibrium(sc, T, force=F, path_axis=0)
    for warm in (True, False):
        alpha, ok = loop.run(loop.params(T, F), 30, warm)
        assert ok.all()
        np.testing.assert_allclose(alpha, r.alpha, rtol=0, atol=1e-9)


def test_path_equilibrium_equals_independent_solves(dma):
    T = np.array([25.0, 62.0])[:, None]
    F = np.linspace(0.0, 2.5, 300)[None, :].repeat(2, axis=0)
    # At the default tolerance two converged solves may differ by about tol / (smallest scaled
    # eigenvalue), here ~1e-8 in strain; solved tighter they agree to round-off.
    r = path_equilibrium(dma, T, force=F, tol=1e-13)
    ref = equilibrium(dma, T, force=F, tol=1e-13)
    np.testing.assert_array_equal(r.converged, ref.converged)
    ok = ref.converged
    assert ok.all()
    np.testing.assert_allclose(r.strain[ok], ref.strain[ok], rtol=0, atol=1e-11)


@pytest.mark.parametrize("spacing", ["even", "random"])
def test_dense_paths_take_their_predicted_starts_and_land_on_the_independent_equilibria(dma, spacing):
    # Dense load paths (a tensile test's rows, 1e5 per temperature): the predictor (quadratic
    # along the path coordinate, the secant where steps are very uneven) fed the carried Newton
    # corrections starts nearly every point within the tolerance (measured: 1e-5 Newton steps
    # per point, even; 0.08, random). Before, every second point (even: 0.50) or every point
    # (random: 1.00) needed one. The helices are those of independent solves, to the tolerance.
    T = np.array([25.0, 62.0])[:, None]
    if spacing == "even":
        F = np.linspace(0.0, 2.0, 100_000)[None, :].repeat(2, axis=0)
    else:
        F = np.sort(np.random.default_rng(1).uniform(0.0, 2.0, (2, 100_000)), axis=1)
    r = equilibrium(dma, T, force=F, path_axis=-1, fallback=False)
    assert np.all(r.status == Status.CONVERGED)
    assert r.iterations.mean() < (0.01 if spacing == "even" else 0.15)
    ref = equilibrium(dma, T, force=F, tol=1e-13)
    np.testing.assert_allclose(r.alpha, ref.alpha, rtol=0, atol=1e-8)
    np.testing.assert_allclose(r.strain, ref.strain, rtol=0, atol=1e-8)


def test_path_stop_leaves_only_points_past_the_stop_unsolved(dma):
    # Parameters far from the data: the 25 C path reaches a limit load at its 26th point.
    sc = dma.with_fitted({"geometry.initial_internal_twist": 450.0, "coupling.B_C1": -8e-4})
    T = np.array([25.0, 62.0])[:, None]
    F = np.linspace(0.0, 2.0, 400)[None, :].repeat(2, axis=0)
    full = equilibrium(sc, T, force=F, path_axis=-1, fallback=False)
    first = np.argmax(full.status[0] != Status.CONVERGED)
    assert full.status[0, first] == Status.LIMIT_POINT and np.all(full.status[1] == Status.CONVERGED)
    for stop, after in (("limit", Status.LIMIT_POINT), ("failure", Status.NO_CONVERGENCE)):
        r = equilibrium(sc, T, force=F, path_axis=-1, fallback=False, path_stop=stop)
        # Up to and at the stop, the same solves; past it, nothing solved.
        np.testing.assert_array_equal(r.status[:, : first + 1], full.status[:, : first + 1])
        np.testing.assert_array_equal(r.alpha[:, : first + 1], full.alpha[:, : first + 1])
        np.testing.assert_array_equal(r.alpha[1], full.alpha[1])
        assert np.all(r.status[0, first + 1 :] == after) and np.all(r.iterations[0, first + 1 :] == 0)
        assert np.all(np.isnan(r.alpha[0, first + 1 :]))
    with pytest.raises(ValueError, match="path_stop = 'limits'"):
        equilibrium(sc, T, force=F, path_axis=-1, path_stop="limits")
    with pytest.raises(ValueError, match="with a path_axis"):
        equilibrium(sc, T, force=F, path_stop="limit")


def test_fit_objective_counts_every_row_and_duplicates_change_nothing(dma, tmp_path):
    # Every row duplicated three times and shuffled: the same mean squared errors, and the
    # per-row predictions are those of the original rows.
    data = read_tensile_csv(SHARED_DATA.parent / "synthetic-dma-B2.csv", dma)
    obj = Objective(dma, data, "B1")
    rng = np.random.default_rng(0)
    idx = rng.permutation(np.repeat(np.arange(data.temperature.size), 3))
    dup = type(data)(
        data.path, data.temperature[idx], data.strain[idx], data.force[idx], data.measured, data.force_column
    )
    obj2 = Objective(dma, dup, "B1")
    assert sum(u.size for u, _ in obj2.paths) == sum(u.size for u, _ in obj.paths)
    # Both ways of mapping equilibria to rows: a block of distinct increasing loads per state
    # (the file as written), and the general one (duplicates, shuffled).
    assert all(obj.in_order) and not any(obj2.in_order)
    params = {"geometry.initial_internal_twist": 70.0, "coupling.B_C1": 3e-6}
    p1, _ = obj.predict(params)
    p2, _ = obj2.predict(params)
    np.testing.assert_array_equal(p2, p1[idx])
    np.testing.assert_allclose(obj2.value(params), obj.value(params), rtol=1e-12)
    # One state at a time (the paper route's pruning) gives the parts of all states at once.
    for o in (obj, obj2):
        both = o.state_errors(params)
        assert [o.state_errors(params, states=[i])[0] for i in range(2)] == both


def test_bulk_csv_reader_equals_the_row_reader(dma, tmp_path):
    from tcpa.io import data as data_mod

    src = SHARED_DATA.parent / "synthetic-dma-B2.csv"
    rows = data_mod.read_tensile_csv(src, dma)
    cols = data_mod._fast_columns(src, ["temperature_C", "strain", "force_N"])
    np.testing.assert_array_equal(cols["temperature_C"], rows.temperature)
    np.testing.assert_array_equal(cols["strain"], rows.strain)
    np.testing.assert_array_equal(cols["force_N"], rows.force)
    # A large file with one bad cell still names its line and column.
    big = tmp_path / "big.csv"
    lines = ["temperature_C,strain,force_N"] + [f"25,{0.001 * k:.6f},{0.01 * k:.4f}" for k in range(60000)]
    lines[40000] = "25,oops,0.5"
    big.write_text("\n".join(lines) + "\n")
    assert big.stat().st_size > 1 << 20
    with pytest.raises(data_mod.DataError, match=r"big.csv:40001: column 'strain': 'oops' is not a number"):
        data_mod.read_tensile_csv(big, dma)
    lines[40000] = "25,0.5,0.5"
    big.write_text("\n".join(lines) + "\n")
    d = data_mod.read_tensile_csv(big, dma)
    assert d.temperature.size == 60000 and d.strain[39999] == 0.5  # line 40001 is row 39999
