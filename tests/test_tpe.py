"""The paper route's sampler and pruner (tcpa.fitting.tpe) against optuna's own TPESampler and
HyperbandPruner: the same proposals, the same pruned trials and the same values, trial by trial,
bit for bit; and the cases' studies side by side give the fits made one after another."""

from __future__ import annotations

import math

import numpy as np
import optuna
import pytest
from conftest import ROOT

import tcpa
from tcpa.fitting.objective import Objective
from tcpa.fitting.optuna_study import fit_paper
from tcpa.fitting.tpe import CachedHyperbandPruner, CachedTPESampler, optunas_own
from tcpa.io.data import read_tensile_csv

optuna.logging.set_verbosity(optuna.logging.WARNING)


def _study(cached: bool, seed: int = 3, **sampler):
    S = CachedTPESampler if cached else optuna.samplers.TPESampler
    P = CachedHyperbandPruner if cached else optuna.pruners.HyperbandPruner
    return optuna.create_study(
        sampler=S(seed=seed, **sampler), pruner=P(min_resource=1, max_resource=2, reduction_factor=3)
    )


def _objective(trial):
    """The paper route's shape on a cheap function: a first state reported at step 1 (the
    pruner's verdict), then the total; values with ties (rounded) and a log-scaled parameter."""
    x = [trial.suggest_float(f"x{i}", -2.0, 3.0 + i) for i in range(3)]
    y = trial.suggest_float("y", 1e-3, 10.0, log=True)
    first = (x[0] - 1.0) ** 2 + 0.1 * round(3.0 * x[1]) ** 2
    trial.report(first, step=1)
    if trial.should_prune():
        raise optuna.TrialPruned()
    total = first + (x[2] - math.log(y)) ** 2
    trial.report(total, step=2)
    return total


def _trace(study):
    return [(t.number, t.state, t.params, t.value, dict(t.intermediate_values)) for t in study.trials]


@pytest.mark.parametrize(
    "options", [{}, {"constant_liar": False}, {"multivariate": False}, {"n_startup_trials": 3}], ids=str
)
def test_the_cached_sampler_and_pruner_propose_and_prune_as_optuna(options):
    a, b = _study(False, **options), _study(True, **options)
    a.optimize(_objective, n_trials=250)
    b.optimize(_objective, n_trials=250)
    ta, tb = _trace(a), _trace(b)
    assert tb == ta
    pruned = sum(t[1] == optuna.trial.TrialState.PRUNED for t in ta)
    assert 0 < pruned < len(ta)  # the pruner decided both ways


def test_a_study_resumed_in_a_new_process_state_proposes_as_optuna():
    """A study continued by a new sampler and pruner (a resumed fit: their caches start empty on
    trials they did not see) goes on as optuna's does."""
    storages = [optuna.storages.InMemoryStorage() for _ in range(2)]
    for cached, st in zip((False, True), storages, strict=True):
        S = CachedTPESampler if cached else optuna.samplers.TPESampler
        P = CachedHyperbandPruner if cached else optuna.pruners.HyperbandPruner
        for part, seed in ((80, 1), (80, 2)):
            study = optuna.create_study(
                study_name="s",
                storage=st,
                load_if_exists=True,
                sampler=S(seed=seed),
                pruner=P(min_resource=1, max_resource=2, reduction_factor=3),
            )
            study.optimize(_objective, n_trials=part)
    a, b = (optuna.load_study(study_name="s", storage=st) for st in storages)
    assert _trace(b) == _trace(a)


def test_running_trials_of_a_shared_study_are_read_as_optuna_reads_them():
    """Trials left running (another process's, in a shared study) enter the constant liar's
    split as optuna's sampler puts them there."""
    traces = []
    for cached in (False, True):
        study = _study(cached)
        study.optimize(_objective, n_trials=40)
        for _ in range(3):  # running trials, with their parameters (one without y)
            t = study.ask()
            for i in range(3):
                t.suggest_float(f"x{i}", -2.0, 3.0 + i)
            if _ < 2:
                t.suggest_float("y", 1e-3, 10.0, log=True)
        study.optimize(_objective, n_trials=60)
        traces.append(_trace(study))
    assert traces[1] == traces[0]
    assert sum(t[1] == optuna.trial.TrialState.RUNNING for t in traces[0]) == 3


def test_more_brackets_are_optunas_hyperband():
    """A Hyperband of several brackets is optuna's own (the cache holds one)."""

    def fn(trial):
        x = trial.suggest_float("x", -3.0, 3.0)
        for step in range(1, 10):
            trial.report((x - 1.0) ** 2 + 1.0 / step, step=step)
            if trial.should_prune():
                raise optuna.TrialPruned()
        return (x - 1.0) ** 2

    runs = []
    for P in (optuna.pruners.HyperbandPruner, CachedHyperbandPruner):
        study = optuna.create_study(
            study_name="s",  # (a trial's bracket follows the study's name)
            sampler=optuna.samplers.TPESampler(seed=0),
            pruner=P(min_resource=1, max_resource=9, reduction_factor=3),
        )
        study.optimize(fn, n_trials=60)
        runs.append(_trace(study))
    assert runs[1] == runs[0]


def test_the_paper_route_fits_as_with_optunas_classes(dma):
    """The paper route on the bundled SYNTHETIC DMA data: the cached classes give the fit that
    optuna's own give, to the last bit."""
    data = read_tensile_csv(ROOT / "experiments" / "synthetic-dma-B2.csv", dma)
    with optunas_own():
        a = fit_paper(Objective(dma, data, "B2"), "memory", "s", 0, 120, "fp")
    b = fit_paper(Objective(dma, data, "B2"), "memory", "s", 0, 120, "fp")
    assert b.params == a.params
    assert b.objective == a.objective
    assert (b.trials, b.pruned) == (a.trials, a.pruned)
    np.testing.assert_array_equal(b.prediction, a.prediction)


def test_cases_side_by_side_fit_as_one_after_another(dma):
    """Every case's study on two worker processes gives the fits made in this process."""
    data = ROOT / "experiments" / "synthetic-dma-B2.csv"
    one = tcpa.fit_coupling(dma, data, case="all", method="paper", trials=25)
    two = tcpa.fit_coupling(dma, data, case="all", method="paper", trials=25, case_workers=2)
    for ra, rb in zip(one.summary.table, two.summary.table, strict=True):
        assert (rb.case, rb.method, rb.params, rb.objective, rb.trials) == (
            ra.case,
            ra.method,
            ra.params,
            ra.objective,
            ra.trials,
        )
    assert two.params == one.params


def test_case_workers_with_processes_on_one_study_is_refused(dma, tmp_path):
    data = ROOT / "experiments" / "synthetic-dma-B2.csv"
    with pytest.raises(tcpa.InputError, match="case_workers"):
        tcpa.fit_coupling(dma, data, case="all", method="paper", trials=5, case_workers=2, workers=2)
    with pytest.raises(tcpa.InputError, match="case_workers"):
        tcpa.fit_coupling(
            dma, data, case="all", method="paper", trials=5, case_workers=2, storage=str(tmp_path / "j.log")
        )


def test_an_optuna_whose_internals_differ_is_sampled_by_its_own_classes(monkeypatch):
    """Where the internals the caches mirror are missing, the classes are optuna's own."""
    from tcpa.fitting import tpe

    monkeypatch.setattr(tpe, "_INTERNALS", False)
    a, b = _study(False), _study(True)
    assert not b.sampler._known and not b.pruner._known
    a.optimize(_objective, n_trials=60)
    b.optimize(_objective, n_trials=60)
    assert _trace(b) == _trace(a)
