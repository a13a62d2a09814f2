"""Heat loss that follows the temperature (the specification, section 14): natural convection evaluated at
every step and radiation, against their closed forms, the steady state they imply, and an
independent ODE integration (second order in the step)."""

import math

import numpy as np
import pytest
from conftest import CONFIGS
from scipy.integrate import solve_ivp

import tcpa
from tcpa.effects.convection_natural import natural_convection_h
from tcpa.effects.radiation import SIGMA
from tcpa.physics.model import build_model
from tcpa.thermal.lumped import length_of, lumped_for, surface_area

NATURAL = {"actuation.convection": "natural", "actuation.h_scale": 1.3, "actuation.emissivity": 0.85}


def _scene(over):
    """The monocoil heated by power, without radiation unless ``over`` gives an emissivity."""
    return tcpa.load_scene(CONFIGS / "monocoil.toml", {"actuation.input": "power", "actuation.emissivity": 0.0, **over})


def test_heat_loss_effects_run_only_when_called_for():
    assert lumped_for(_scene({})).loss is None
    # Radiation is on by default (emissivity 0.9, a polymer surface).
    default = tcpa.load_scene(CONFIGS / "monocoil.toml")
    assert default.actuation.emissivity == 0.9 and "radiation" in [e.name for e in build_model(default).effects]
    names = [e.name for e in build_model(_scene(NATURAL)).effects]
    assert "natural_convection" in names and "radiation" in names
    assert "radiation" not in [e.name for e in build_model(_scene({"actuation.convection": "natural"})).effects]


def test_conductance_is_the_sum_of_its_closed_forms():
    sc = _scene(NATURAL)
    lump, A, D = lumped_for(sc), surface_area(sc), length_of(sc)
    for T in (26.0, 60.0, 140.0):
        Tk, Ta = T + 273.15, 25.0 + 273.15
        conv = 1.3 * natural_convection_h(D, T - 25.0, 25.0) * A
        rad = 0.85 * SIGMA * A * (Tk**4 - Ta**4) / (Tk - Ta)
        assert lump.conductance(T, 25.0) == pytest.approx(conv + rad, rel=1e-12)
    # At T = T_amb radiation tends to 4 eps sigma A T^3 (the factorised form has no 0/0).
    rad_only = lumped_for(_scene({"actuation.emissivity": 0.85}))
    h_const = rad_only.conductance(25.0, 25.0) - 0.85 * 4 * SIGMA * A * (298.15**3)
    assert h_const == pytest.approx(lumped_for(_scene({})).G, rel=1e-12)


def test_long_power_step_settles_where_power_equals_loss():
    sc = _scene(NATURAL)
    lump = lumped_for(sc)
    P, T = 0.05, 25.0  # settles about 10 C up: far from the nominal 40 C of the constant h
    for _ in range(4000):
        T, _ = lump.step(T, 0.5, power=P, T_amb=25.0)
    assert P == pytest.approx(lump.conductance(T, 25.0) * (T - 25.0), rel=1e-9)
    # The constant-h model would settle elsewhere: the loss is not linear in T.
    assert abs(T - (25.0 + P / lump.G)) > 1.0


def _ode(lump, P, t_end):
    f = lambda t, y: [(P - lump.conductance(y[0] + 25.0, 25.0) * y[0]) / lump.C_th]  # noqa: E731
    return 25.0 + solve_ivp(f, (0, t_end), [0.0], method="DOP853", rtol=1e-12, atol=1e-12).y[0, -1]


def test_steps_are_second_order_against_an_independent_integration():
    lump = lumped_for(_scene(NATURAL))
    P, t_end = 0.25, 20.0
    ref = _ode(lump, P, t_end)
    errs = []
    for n in (10, 20, 40, 80):
        T = 25.0
        for _ in range(n):
            T, _ = lump.step(T, t_end / n, power=P, T_amb=25.0)
        errs.append(abs(T - ref))
    rates = [math.log2(errs[i] / errs[i + 1]) for i in range(3)]
    assert all(1.8 < r < 2.3 for r in rates), (errs, rates)
    assert errs[-1] < 1e-3


def test_a_run_with_heat_loss_effects_keeps_its_energy_balance():
    # Electrical energy in = heat stored + heat lost, the loss integrated along the path by the
    # trapezoid rule on a fine step (second order, as the steps).
    sc = _scene({**NATURAL, "actuation.profile": "step", "actuation.amplitude": 0.2, "actuation.duration": 60.0})
    lump = lumped_for(sc)
    n = 6000
    t = np.linspace(0.0, 60.0, n + 1)
    T = np.empty(n + 1)
    T[0] = 25.0
    for i in range(n):
        T[i + 1], _ = lump.step(T[i], t[1], power=0.2, T_amb=25.0)
    loss = np.array([lump.conductance(x, 25.0) * (x - 25.0) for x in T])
    lost = float(np.sum(0.5 * (loss[1:] + loss[:-1]) * np.diff(t)))
    assert 0.2 * 60.0 == pytest.approx(lump.C_th * (T[-1] - 25.0) + lost, rel=1e-5)


def test_each_effects_step_function_is_its_conductance_to_the_last_bit():
    """What a time step calls (``conductance_of``, constants computed once) is the effect's
    ``conductance`` exactly, and the lumped loss their sum in order, from zero."""
    sc = _scene(NATURAL)
    A, D = surface_area(sc), length_of(sc)
    effects = [e for e in build_model(sc).effects if e.name in ("natural_convection", "radiation")]
    assert len(effects) == 2
    lump = lumped_for(sc)
    for T in np.concatenate([np.linspace(-20.0, 250.0, 541), [25.0, 25.0 + 1e-9]]):
        for T_amb in (25.0, 40.0):
            parts = [e.conductance(sc, A, D, float(T), T_amb) for e in effects]
            for e, v in zip(effects, parts, strict=True):
                assert e.conductance_of(sc, A, D)(float(T), T_amb) == v
            assert lump.loss(float(T), T_amb) == 0.0 + sum(parts)


# -- the correlation's length follows the coil's openness (section 14) ------------------------

# Issue 45's table of the Churchill-Chu h [W/(m^2 K)] for two cylinders in air, quoted to the unit.
CHURCHILL_CHU_TABLE = {(1.6e-3, 50.0): 20.0, (1.6e-3, 300.0): 26.0, (0.4e-3, 50.0): 48.0, (0.4e-3, 300.0): 56.0}


def test_the_correlation_gives_the_tabulated_h_of_a_thick_and_a_thin_cylinder():
    for (D, dT), h in CHURCHILL_CHU_TABLE.items():
        assert natural_convection_h(D, dT, 25.0) == pytest.approx(h, abs=0.5)
    # The thin thread loses two to three times the heat per area of a cylinder four times as thick.
    for dT in (50.0, 300.0):
        assert 2.0 < natural_convection_h(0.4e-3, dT) / natural_convection_h(1.6e-3, dT) < 3.0


def test_the_length_is_the_outer_diameter_closed_the_fibre_open_and_a_geometric_blend_between():
    from tcpa.effects.convection_natural import convection_length

    d, D = 0.4e-3, 2.0e-3
    assert convection_length(d, D, -0.1e-3) == D and convection_length(d, D, 0.0) == D
    assert convection_length(d, D, d) == pytest.approx(d, rel=1e-15)
    assert convection_length(d, D, 5 * d) == pytest.approx(d, rel=1e-15)
    assert convection_length(d, D, 0.5 * d) == pytest.approx(math.sqrt(d * D), rel=1e-14)
    blend = [convection_length(d, D, g) for g in np.linspace(0.0, d, 11)]
    assert all(a > b for a, b in zip(blend, blend[1:], strict=False))  # from D down to d
    assert convection_length(d, D, 0.5 * d, "outer") == D and convection_length(d, D, 0.0, "fiber") == d
    with pytest.raises(ValueError, match="openness"):
        convection_length(d, D, 0.0, "inner")


def test_a_scene_takes_its_length_from_its_rest_pitch():
    # The monocoil's recorded geometry, computed here from the record's own numbers (coil radius
    # to the centre line and coils per metre), not through the rest helix.
    d, R, n = 0.74e-3, 0.8162e-3, 732.0
    gap, D_o = 1.0 / n - d, 2 * R + d
    w = gap / d
    assert 0 < w < 1  # open by less than a fibre diameter: a blend
    sc = _scene({})
    assert length_of(sc) == pytest.approx(D_o ** (1 - w) * d**w, rel=1e-12)
    assert length_of(_scene({"actuation.convection_length": "outer"})) == pytest.approx(D_o, rel=1e-12)
    assert length_of(_scene({"actuation.convection_length": "fiber"})) == d
    # The constant h of a scene is the correlation once, at that length.
    assert lumped_for(sc).G == pytest.approx(
        natural_convection_h(D_o ** (1 - w) * d**w, 40.0, 25.0) * surface_area(sc), rel=1e-12
    )
    # A straight fibre is a thin cylinder.
    fibre = tcpa.load_scene(CONFIGS / "torsion.toml")
    assert fibre.geometry is None and length_of(fibre) == fibre.material.fiber_diameter


def test_an_unknown_length_is_refused_naming_the_field():
    with pytest.raises(Exception, match="convection_length"):
        _scene({"actuation.convection_length": "inner"})


def test_the_published_correlations_and_their_spread():
    """The three correlations at the published example (Pr 0.69, Gr 2.63e9: Incropera's Example
    9.2 for Churchill-Chu, 139.13; the ht library's documented values for the others, 151.39 and
    122.99), and the spread that bounds the scale: Kuehn-Goldstein over Churchill-Chu at a thin
    thread's Rayleigh numbers."""
    from tcpa.effects.convection_natural import correlation_spread, nusselt, rayleigh
    from tcpa.thermal.identify import correlation_scale

    Ra = 0.69 * 2.63e9
    assert nusselt(Ra, "churchill-chu", Pr=0.69) == pytest.approx(139.13493970073597, rel=1e-12)
    assert nusselt(Ra, "morgan", Pr=0.69) == pytest.approx(151.3881997228419, rel=1e-12)
    assert nusselt(Ra, "kuehn-goldstein", Pr=0.69) == pytest.approx(122.99323525628186, rel=1e-12)
    Ra_thread = rayleigh(1e-3, 50.0)
    r = correlation_spread(1e-3, 50.0, 50.0)
    assert r == pytest.approx(nusselt(Ra_thread, "kuehn-goldstein") / nusselt(Ra_thread, "churchill-chu"), rel=1e-12)
    assert 1.25 < correlation_spread(0.4e-3, 1.0, 155.0) < 1.45
    sc = tcpa.load_scene(CONFIGS / "coated-thread.toml")
    lo, hi, logged = correlation_scale(sc)
    assert (
        lo == pytest.approx(1 / hi)
        and logged
        and hi
        == pytest.approx(
            correlation_spread(0.4e-3, 1.0, sc.material.anneal_temperature - sc.actuation.ambient), rel=1e-12
        )
    )
