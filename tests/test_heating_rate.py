"""One parameter set against both of the paper's softening tables (the specification, section
16, "the heating rate"): the lag on a shift of one is section 13's closed form; the bending
slopes say which groups lag; a shift that needs an unphysical equilibrium law says so."""

from __future__ import annotations

import math

import pytest
from conftest import CONFIGS
from scipy.optimize import brentq

from tcpa.scene import load_scene
from tcpa.thermal.lumped import ramp_fraction
from tcpa.thermal.rates import DMA_RATE, WATER_RATE, both_tables, ramp_fraction_on_shift, table_test

FLAT = dict(t_ref=800.0, E_a=1e-9, T_ref=100.0)  # a shift of one


@pytest.fixture(scope="module")
def tests():
    return (
        table_test(load_scene(CONFIGS / "dma.toml"), "DMA", DMA_RATE),
        table_test(load_scene(CONFIGS / "water.toml"), "water", WATER_RATE),
    )


def test_the_tables_slopes_are_the_scenes(tests):
    slow, fast = tests
    assert slow.amorphous_slope == pytest.approx(-7e-7 / 5.5e-5)
    assert fast.amorphous_slope == pytest.approx(-8e-8 / 2.8e-5)
    assert (slow.T_0, slow.T_1, fast.T_0, fast.T_1) == (25.0, 62.0, 25.0, 77.0)


@pytest.mark.parametrize("rate,t_m,span", [(0.15, 2.0, 37.0), (41.0, 2.0, 52.0), (41.0, 0.05, 52.0)])
def test_a_shift_of_one_is_the_ramp_closed_form(rate, t_m, span):
    assert ramp_fraction_on_shift(rate, 25.0, 25.0 + span, t_m, FLAT) == pytest.approx(
        ramp_fraction(rate, t_m, span), rel=1e-9
    )


def test_one_lag_on_a_shift_of_one_is_the_closed_forms_root(tests):
    slow, fast = tests
    r = both_tables(slow, fast, **FLAT)
    target = fast.amorphous_slope / slow.amorphous_slope

    def ratio(log_t):
        t = math.exp(log_t)
        return (
            ramp_fraction(fast.rate, t, fast.T_1 - fast.T_0) / ramp_fraction(slow.rate, t, slow.T_1 - slow.T_0) - target
        )

    assert r.solved
    assert r.lag_s == pytest.approx(math.exp(brentq(ratio, math.log(1e-6), math.log(1e6))), rel=1e-6)
    assert r.equilibrium_slope * r.fraction["water"] == pytest.approx(fast.amorphous_slope, rel=1e-6)


@pytest.mark.parametrize("E_a", [1e-9, 1e5, 2e5])
def test_the_bending_slopes_say_only_the_amorphous_phase_lags(tests, E_a):
    """The tables' bending slopes (-0.128 and -0.143 %/C) are 10 % apart: a lag of the amorphous
    phase alone leaves them so; a lag of every group (section 13) would put the water test's at
    about a fifth of the DMA's, 80 % off, whatever the shift."""
    slow, fast = tests
    r = both_tables(slow, fast, t_ref=800.0, E_a=E_a, T_ref=100.0)
    assert r.solved
    b = r.bending["water"]
    assert b["amorphous_lag"] / b["observed"] == pytest.approx(slow.bending_slope / fast.bending_slope)
    assert abs(b["amorphous_lag"] / b["observed"] - 1) == pytest.approx(0.103, abs=0.002)
    assert abs(b["every_group_lags"] / b["observed"] - 1) > 0.75
    assert "10% off with the amorphous phase alone lagging" in r.message


def test_a_shift_that_needs_an_unphysical_law_says_so(tests):
    """WLF with the universal constants above the paper's DSC glass transition (45 C): the lag
    that gives the ratio leaves the slow test almost unsoftened, and the equilibrium law that
    needs makes C_tot negative within the tests' range."""
    slow, fast = tests
    r = both_tables(slow, fast, t_ref=800.0, E_a=2e5, T_ref=100.0, T_g=45.0)
    assert not r.solved
    assert r.message.startswith("no physical lag on this shift")
    assert r.equilibrium_slope * (77.0 - 25.0) < -1.0


def test_the_heating_rate_command(tmp_path):
    from tcpa_cli.main import app
    from typer.testing import CliRunner

    out = tmp_path / "hr.h5"
    r = CliRunner().invoke(
        app, ["heating-rate", str(CONFIGS / "dma.toml"), str(CONFIGS / "water.toml"), "-o", str(out)]
    )
    assert r.exit_code == 0, r.output
    first = r.output.splitlines()[0]
    assert (
        first.startswith("heating-rate: ok (2 tests; a lag of ") and "10% off with the amorphous phase alone" in first
    )
    assert out.exists()


def test_no_physical_lag_is_said_on_the_first_line():
    from tcpa.stages.heating_rate import heating_rate

    slow = load_scene(CONFIGS / "dma.toml").with_values({"material.relaxation_glass_temperature": 45.0})
    res = heating_rate(slow, load_scene(CONFIGS / "water.toml"), names=("DMA", "water"))
    assert not res.summary.solved and not res.params
    assert res.first_line().startswith("heating-rate: done (2 tests); no physical lag on this shift")
