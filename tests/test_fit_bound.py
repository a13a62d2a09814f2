"""The fast route's multistart ranks its starts by exact values computed only where they can
matter (tcpa.fitting.fast.best_starts): the lower bound from the warm-started paths alone is
never above the exact objective, and the chosen starts are those of the exact values of every
start (an independent computation: all of them, ranked)."""

import numpy as np
import pytest
from scipy.stats import qmc

from tcpa.fitting.fast import best_starts
from tcpa.fitting.objective import Objective
from tcpa.io.data import read_tensile_csv
from tcpa.io.paths import experiments_dir


@pytest.fixture
def data(dma):
    return read_tensile_csv(experiments_dir() / "synthetic-dma-B2.csv", dma)


@pytest.mark.parametrize("case", ["A2", "B1", "C2"])
def test_the_bound_is_below_the_value_and_the_chosen_starts_are_the_best(dma, data, case):
    obj = Objective(dma, data, case)
    U = qmc.Sobol(d=len(obj.names), scramble=True, seed=3).random(32)
    exact = np.array([obj.value(obj.params(u)) for u in U])
    bound = np.array([obj.lower_bound(obj.params(u)) for u in U])
    assert np.all(bound <= exact * (1 + 1e-12) + 1e-300)
    # Somewhere the bound is tight (every point exact on the path), somewhere it is not.
    assert np.any(np.isclose(bound, exact, rtol=1e-12)) and np.any(bound < 0.9 * exact)
    for polish in (1, 3):
        assert list(best_starts(obj, U, polish)) == list(np.argsort(exact, kind="stable")[:polish])


@pytest.mark.parametrize("case", ["A2", "C2"])
def test_value_above_is_the_value_or_a_bound_over_the_cap(dma, data, case):
    obj = Objective(dma, data, case)
    U = qmc.Sobol(d=len(obj.names), scramble=True, seed=5).random(16)
    exact = np.array([obj.value(obj.params(u)) for u in U])
    certified = 0
    for cap in (np.median(exact), np.min(exact), np.inf):
        for u, e in zip(U, exact, strict=True):
            v, is_value = obj.value_above(obj.params(u), cap)
            if is_value:  # the value, always when it is within the cap
                assert v == e
            else:  # a certificate: above the cap, and still a lower bound of the value
                assert e > cap and cap < v <= e * (1 + 1e-12)
                certified += 1
    assert certified > 0  # some starts were shown to exceed a cap without their value
