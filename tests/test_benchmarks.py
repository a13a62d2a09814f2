"""pytest-benchmark cases for the figures of ``tcpa benchmark`` (disabled in the default run:
``pytest --benchmark-enable tests/test_benchmarks.py`` runs them). They time; they assert only
that what was timed converged, never a speed."""

import numpy as np
import pytest

from tcpa.benchmark.bench import SCENES
from tcpa.physics.model import build_model
from tcpa.solver import equilibrium


@pytest.fixture(autouse=True)
def _only_when_enabled(request):
    cfg = request.config
    if cfg.getoption("benchmark_disable", default=True) and not cfg.getoption("benchmark_enable", default=False):
        pytest.skip("benchmarks are disabled (run with --benchmark-enable)")


@pytest.fixture(params=list(SCENES))
def scene(request, dma):
    return dma.with_values(SCENES[request.param])


GRID = (np.linspace(25.0, 62.0, 1000)[:, None], np.linspace(0.0, 2.0, 1000)[None, :])


def test_warm_path_1m_points(benchmark, scene):
    T, F = GRID
    equilibrium(scene, T[:2], force=F, path_axis=1)
    r = benchmark.pedantic(lambda: equilibrium(scene, T, force=F, path_axis=1), rounds=5, iterations=1)
    assert r.converged.all()


def test_independent_1m_points(benchmark, scene):
    T, F = GRID
    equilibrium(scene, T[:2], force=F)
    r = benchmark.pedantic(lambda: equilibrium(scene, T, force=F), rounds=5, iterations=1)
    assert r.converged.all()


def test_scipy_loop_warm_2000_points(benchmark, scene):
    from tcpa.benchmark.baseline import ScipyLoop

    loop = ScipyLoop(build_model(scene))
    T, F = np.full(2000, 40.0), np.tile(np.linspace(0.0, 2.0, 1000), 2)
    P = loop.params(T, F)
    _, ok = benchmark.pedantic(lambda: loop.run(P, 1000, True), rounds=3, iterations=1)
    assert ok.all()


def test_paper_sweep_500k_equilibria(benchmark, dma):
    from tcpa.coils.work_maps import max_work_map

    SI, TW, R = np.linspace(1.5, 8.0, 50), np.linspace(0.0, 200.0, 50), np.geomspace(2e-3, 2.0, 100)
    max_work_map(dma, SI[:2, None], 1.1, TW[None, :2], R)
    m = benchmark.pedantic(lambda: max_work_map(dma, SI[:, None], 1.1, TW[None, :], R), rounds=5, iterations=1)
    assert m["equilibria"] == 500_000


def test_fit_coupling_b1_on_1m_row_csv(benchmark, tmp_path):
    from tcpa.benchmark.bench import fit_large_cost

    r = benchmark.pedantic(lambda: fit_large_cost(tmp_path), rounds=1, iterations=1)
    assert r["rows_counted"] == r["rows"] == 1_000_000


@pytest.mark.parametrize("path", ["compiled", "plan", "python"])
def test_fit_evaluation_one_residual_vector(benchmark, path):
    from tcpa.benchmark.bench import real_fit_objective

    obj, us = real_fit_objective()
    obj.use_plan, obj.use_compiled = path != "python", path == "compiled"
    r = benchmark.pedantic(lambda: obj.residuals(us[0]), rounds=300, iterations=1, warmup_rounds=20)
    assert obj.path == path
    assert np.isfinite(r).all()


@pytest.mark.parametrize("path", ["compiled", "plan", "python"])
def test_fit_evaluation_a_jacobians_columns(benchmark, path):
    from tcpa.benchmark.bench import real_fit_objective

    obj, us = real_fit_objective()
    obj.use_plan, obj.use_compiled = path != "python", path == "compiled"
    rs = benchmark.pedantic(lambda: obj.residuals_many(us), rounds=100, iterations=1, warmup_rounds=10)
    assert obj.path == path
    for u, r in zip(us, rs, strict=True):  # each column that of its own evaluation
        np.testing.assert_array_equal(r, obj.residuals(u))


@pytest.mark.parametrize("sampler", ["optuna", "cached"])
def test_paper_route_1000_trials(benchmark, dma, sampler):
    """The paper route on case B2 (SYNTHETIC DMA data), with optuna's own sampler and pruner or
    the cached ones (tcpa.fitting.tpe)."""
    from contextlib import nullcontext

    from tcpa.fitting.objective import Objective
    from tcpa.fitting.optuna_study import fit_paper
    from tcpa.fitting.tpe import optunas_own
    from tcpa.io.data import read_tensile_csv
    from tcpa.io.paths import experiments_dir

    data = read_tensile_csv(experiments_dir() / "synthetic-dma-B2.csv", dma)
    with optunas_own() if sampler == "optuna" else nullcontext():
        fit = benchmark.pedantic(
            lambda: fit_paper(Objective(dma, data, "B2"), "memory", "b", 0, 1000, "b"), rounds=1, iterations=1
        )
    assert fit.trials == 1000 and np.isfinite(fit.objective)


#: The coated thread lifting its weight at 2 W (261 steps), elastic and with its stored twist
#: relaxing in time (one term, two terms) or its amorphous modulus lagging: what carrying a
#: state costs a run (tcpa.thermal.state.carry).
CARRIED = {
    "elastic": {},
    "relaxing": {"model.twist_relaxation": True, "material.relaxation_time": 800.0},
    "relaxing-2-terms": {
        "model.twist_relaxation": True,
        "material.relaxation_time": 800.0,
        "material.relaxation_weight_2": 0.4,
        "material.relaxation_ratio_2": 0.03,
    },
    "amorphous-lag": {"model.amorphous_lag": 1.0},
}


@pytest.mark.parametrize("case", list(CARRIED))
def test_a_run_with_its_states_carried(benchmark, case):
    from tcpa.io.paths import configs_dir
    from tcpa.scene import load_scene
    from tcpa.thermal.response import run

    sc = load_scene(configs_dir() / "coated-thread.toml").with_values(
        {"actuation.load": "isobaric", "actuation.amplitude": 2.0, **CARRIED[case]}
    )
    run(sc)
    r = benchmark.pedantic(lambda: run(sc), rounds=10, iterations=1)
    assert np.all(r["status"] == 0)
