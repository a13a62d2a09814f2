from pathlib import Path

import pytest

import tcpa

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
SHARED_DATA = ROOT / "experiments" / "data"  # copies of public measurements, shipped with their provenance

#: The second tier: tests that took 5 s or more each on 2 workers (pytest -n 2 --durations), run
#: with --all (and by .ci/run); the default tier runs the rest.
HEAVY = {
    "test_every_module_imports_alone_in_a_fresh_interpreter",
    "test_cli_page_commands_run",
    "test_benchmark_quick_runs",
    "test_killed_fit_resumes",
    "test_validate_your_own_specimen_without_a_recorded_link",
    "test_readme_examples_run_and_print_what_the_readme_shows",
    "test_the_temperature_path_agrees_with_an_independent_ode_solution",
    "test_independent_processes_share_one_study",
    "test_killed_sweep_keeps_its_chunks_and_resumes",
    "test_synthetic_targets_fit_and_prediction",
    "test_processes_started_together_compile_the_kernel_once",
    "test_validate_transfer_writes_its_result_and_figure",
    "test_the_lag_is_recovered_and_chosen_by_aic",
    "test_worker_processes_and_dask_workers_know_an_entry_point_effect",
    "test_cosserat_rod_agrees_with_the_material_reading_quick",
    "test_bootstrap_is_the_same_on_any_executor",
    "test_an_absolute_force_is_the_pretension_plus_the_change",
    "test_sweep_on_a_running_dask_cluster_from_the_command_line",
    "test_the_glass_law_is_chosen_when_the_record_has_one",
    "test_the_fit_stays_below_the_annealing_temperature",
    "test_like_real_records_fit_one_power_predict_the_others",
    "test_data_page_shows_the_shipped_lab_files_and_what_inspect_prints",
    "test_a_dask_worker_killed_mid_sweep_changes_nothing",
    "test_an_isotonic_displacement_run_is_fitted_too",
    "test_chunked_sweep_on_two_workers_equals_the_single_process_sweep",
    "test_quick_rows_time_this_tree_against_a_checkout",
}


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False, help="run long reproductions")
    parser.addoption("--all", action="store_true", default=False, help="run every tier (the heavy tests too)")


def pytest_collection_modifyitems(config, items):
    slow = pytest.mark.skip(reason="long reproduction: use --runslow")
    heavy = pytest.mark.skip(reason="heavy tier: use --all")
    for item in items:
        if item.originalname in HEAVY:
            item.add_marker(pytest.mark.heavy)
            if not config.getoption("--all") and not config.getoption("--runslow"):
                item.add_marker(heavy)
        if "slow" in item.keywords and not config.getoption("--runslow"):
            item.add_marker(slow)


@pytest.fixture
def dma():
    return tcpa.load_scene(CONFIGS / "dma.toml")


@pytest.fixture
def water():
    return tcpa.load_scene(CONFIGS / "water.toml")


def isotropic(**extra):
    """The paper's isotropic analysis: case A0, straight untwisted rest, no softening."""
    over = {
        "model.rest": "straight",
        "model.torsion": "A",
        "model.coupling": 0,
        "model.softening": [],
        "boundary.torsion": "free",
    }
    over.update(extra)
    return tcpa.load_scene(CONFIGS / "dma.toml", over)
