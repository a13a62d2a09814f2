"""A thin coated thread in an open coil (configs/coated-thread.toml), heated at 1-4 W in still
air: its SYNTHETIC isometric runs (tcpa.testing.synthetic.SYNTHETIC_COATED, made with the
convection at the length of the coil's openness, here the fibre's diameter, radiation of a silver
surface and a glass-transition law) fitted on two powers and predicted at the two others, beside
both baselines fitted on the same runs (issue targets: a held-out power below the first-order
baseline when extrapolating and below the two-time-constant baseline when interpolating; every
run's fibre below the annealing temperature). The same runs fitted with the coil's outer
diameter as the length cannot reach the thread's loss: its scale ends on its bound."""

import pytest
from conftest import CONFIGS

import tcpa
from tcpa.io.paths import configs_dir, experiments_dir
from tcpa.stages.fit_thermal import fit_thermal
from tcpa.testing.synthetic import COATED_POWERS, SYNTHETIC_COATED, coated_csv, coated_name
from tcpa.thermal import identify as I
from tcpa.thermal.lumped import length_of

GLASS_NATURAL = I.Mechanism("glass_transition", "natural", False)


@pytest.fixture(scope="module")
def coated():
    return tcpa.load_scene(CONFIGS / "coated-thread.toml")


def test_the_thread_is_a_thin_cylinder_and_its_shipped_runs_are_the_generators(coated, tmp_path):
    # Open by 1.5 fibre diameters: the correlation's length is the fibre's own diameter.
    assert length_of(coated) == coated.material.fiber_diameter == 0.4e-3
    for i, P in enumerate(COATED_POWERS):
        made = coated_csv(configs_dir(), P, tmp_path / coated_name(P), seed=30 + i)
        assert made.read_text() == (experiments_dir() / coated_name(P)).read_text()
        assert made.read_text().startswith("# SYNTHETIC")


def _rows(res):
    return {float(r["run"].split("(")[1].split(" ")[0]): r for r in res.summary.runs}


def _fit(scene):
    runs = {P: experiments_dir() / coated_name(P) for P in COATED_POWERS}
    return fit_thermal(scene, [runs[1.0], runs[3.0]], predict=[runs[2.0], runs[4.0]], mechanisms_spec=[GLASS_NATURAL])


@pytest.mark.heavy
def test_two_powers_predict_the_two_others_below_both_baselines(coated):
    res = _fit(coated)
    rows = _rows(res)
    assert res.failed == 0 and [rows[P]["held"] for P in (2.0, 4.0)] == ["interpolation", "extrapolation"]
    assert rows[2.0]["rmse_model"] < rows[2.0]["rmse_two_tau"]  # interpolating
    assert rows[4.0]["rmse_model"] < rows[4.0]["rmse_first_order"]  # extrapolating
    assert all(r["hottest_C"] < coated.material.anneal_temperature for r in rows.values())
    assert all(r["model_pct_of_peak"] < 2.0 for r in rows.values())
    # The loss and the transition recovered (true: the correlation itself, T_g 70 C, width
    # 15 C). The scene's rigidities are a scaled table's, a third of the muscle's: the stored
    # twist and the rubbery fractions make up for them, and one ends on its bound (a finding the
    # first line says), which the isotonic runs below expose.
    p, u = res.params, res.summary.uncertainty
    assert p["actuation.h_scale"] == pytest.approx(1.0, rel=0.01)
    for name in ("material.glass_transition_temperature", "material.glass_transition_width"):
        truth = SYNTHETIC_COATED[name]
        assert abs(p[name] - truth) <= max(0.1 * truth, 2 * u[name]), name
    for name in res.summary.at_bound:
        assert name in res.first_line()


@pytest.mark.heavy
def test_the_outer_diameter_cannot_reach_the_threads_loss(coated):
    open_fit = _rows(_fit(coated))
    outer = _fit(coated.with_values({"actuation.convection_length": "outer"}))
    from tcpa.thermal.identify import correlation_scale

    top = correlation_scale(coated.with_values({"actuation.convection_length": "outer"}))[1]
    assert outer.params["actuation.h_scale"] == pytest.approx(top) and "actuation.h_scale" in outer.summary.at_bound
    rows = _rows(outer)
    assert all(rows[P]["rmse_model"] > 2 * open_fit[P]["rmse_model"] for P in COATED_POWERS)


# -- a supply held at a voltage or a current (issue: the resistance's coefficient) -----------

#: Levels of about 1, 2, 3 and 4 W at the thread's 13 ohm, and the coefficient that made them.
SUPPLIES = {"voltage": (3.6, 5.1, 6.2, 7.2), "current": (0.28, 0.39, 0.48, 0.55)}
BETA = 2e-3


@pytest.mark.heavy
@pytest.mark.parametrize("kind", sorted(SUPPLIES))
def test_a_held_voltage_or_current_identifies_the_resistance_coefficient_from_force_alone(coated, kind, tmp_path):
    from tcpa.testing.synthetic import joule_csv

    levels = SUPPLIES[kind]
    truth = coated.with_values({**SYNTHETIC_COATED, "actuation.input": kind, "actuation.resistance_coefficient": BETA})
    paths = [
        joule_csv(truth, v, tmp_path / f"{i}.csv", seed=50 + i, origin="configs/coated-thread.toml", truth={})
        for i, v in enumerate(levels)
    ]
    scene = coated.with_values({"actuation.input": kind})  # the coefficient starts at the scene's 0
    res = fit_thermal(scene, [paths[0], paths[2]], predict=[paths[1], paths[3]], mechanisms_spec=[GLASS_NATURAL])
    p, u = res.params, res.summary.uncertainty
    assert abs(p["actuation.resistance_coefficient"] - BETA) <= max(
        0.1 * BETA, 2 * u["actuation.resistance_coefficient"]
    )
    assert p["actuation.h_scale"] == pytest.approx(1.0, rel=0.03)
    assert f"held at a {kind}" in res.summary.identification
    rows = res.summary.runs
    assert [r["held"] for r in rows[2:]] == ["interpolation", "extrapolation"]
    assert rows[2]["rmse_model"] < rows[2]["rmse_two_tau"] and rows[3]["rmse_model"] < rows[3]["rmse_first_order"]
    assert res.failed == 0


def test_a_held_power_does_not_free_the_resistance_coefficient(coated, tmp_path):
    from tcpa.thermal.records import read_record

    rec = read_record(experiments_dir() / coated_name(1.0), coated)
    assert rec.kind == "power"
    assert "actuation.resistance_coefficient" not in I.free_parameters(coated, GLASS_NATURAL, [rec])


# -- identification across tests: a static test fixes the law (issue: one power step) ---------


def _one_power(scene, static=None):
    runs = {P: experiments_dir() / coated_name(P) for P in COATED_POWERS}
    return fit_thermal(
        scene, [runs[1.0]], predict=[runs[P] for P in (2.0, 3.0, 4.0)], mechanisms_spec=[GLASS_NATURAL], static=static
    )


@pytest.mark.heavy
def test_with_the_static_test_one_power_step_predicts_every_other_power(coated, tmp_path):
    from tcpa.testing.synthetic import COATED_STATIC

    static = experiments_dir() / COATED_STATIC
    res = _one_power(coated, static)
    rows = _rows(res)
    # The transition from the static test (true: T_g 70 C, width 15 C), with the rigidities and
    # the stored twist it holds at three strains (the torsion's and the twist within 20 %: true
    # 4.23e-6 N m^2 and 520 rad/m; the bending and the rubbery fractions trade with one another).
    p = res.params
    assert p["material.glass_transition_temperature"] == pytest.approx(70.0, rel=0.05)
    assert p["material.glass_transition_width"] == pytest.approx(15.0, rel=0.1)
    assert p["material.torsional_rigidity"] == pytest.approx(4.23e-6, rel=0.2)
    assert p["geometry.initial_internal_twist"] == pytest.approx(520.0, rel=0.2)
    assert "fixed by a static test" in res.summary.identification and str(static) in res.summary.identification
    assert "material.glass_transition_temperature" not in res.summary.uncertainty  # fixed, not fitted here
    # The 1 W run reaches 56 C; the others, to 137 C, are each within 5 % of their peaks.
    assert all(rows[P]["model_pct_of_peak"] < 5.0 for P in (2.0, 3.0, 4.0)), rows
    assert res.failed == 0
    # Without the static test the one run cannot fix the law beyond its own temperatures.
    alone = _rows(_one_power(coated))
    assert alone[4.0]["model_pct_of_peak"] > 10.0 > rows[4.0]["model_pct_of_peak"]
    # The same law from a saved fit result as from the test itself.
    saved = res.saved(tmp_path / "with-static.h5")
    again = _one_power(coated, saved.path)
    fixed = [n for n in p if n.startswith(("material.", "geometry."))]  # the law, rigidities and twist
    assert {n: again.params[n] for n in fixed} == {n: p[n] for n in fixed}


def test_a_result_without_the_law_is_refused_naming_what_it_lacks(coated, tmp_path):
    from tcpa.errors import InputError

    linear = fit_thermal(
        coated, [experiments_dir() / coated_name(1.0)], mechanisms_spec=[I.Mechanism("linear", "natural", False)]
    ).saved(tmp_path / "linear.h5")  # a result of the linear law: slopes, no glass transition
    with pytest.raises(
        InputError, match="does not hold the glass_transition law's material.glass_transition_temperature"
    ):
        _one_power(coated, linear.path)


# -- across load conditions: isometric and isotonic runs of one muscle ------------------------


def _runs(test):
    return {P: experiments_dir() / coated_name(P, test) for P in COATED_POWERS}


def test_a_run_takes_the_load_its_test_held(coated, tmp_path):
    from tcpa.errors import DataError
    from tcpa.thermal.records import read_record

    lifted = read_record(_runs("isotonic")[2.0], coated)  # an isometric scene that states its weight
    held = read_record(_runs("isometric")[2.0], coated)
    assert (lifted.test, lifted.load) == ("isotonic", {"actuation.load": "isobaric"})
    assert (held.test, held.load) == ("isometric", {})
    unstated = tcpa.load_scene(CONFIGS / "joule.toml")  # isometric, no weight stated
    with pytest.raises(DataError, match="state actuation.force"):
        read_record(_runs("isotonic")[2.0], unstated)


@pytest.mark.heavy
def test_isometric_runs_and_one_isotonic_run_predict_the_other_isotonic_runs(coated):
    iso, ton = _runs("isometric"), _runs("isotonic")
    res = fit_thermal(coated, [*iso.values(), ton[1.0]], predict=[ton[P] for P in (2.0, 3.0, 4.0)],
                      mechanisms_spec=[GLASS_NATURAL])  # fmt: skip
    assert {"material.bending_rigidity", "material.torsional_rigidity"} <= set(res.params)  # the compliance freed
    held = [r for r in res.summary.runs if r["role"] == "predict"]
    assert [r["test"] for r in held] == ["isotonic"] * 3
    assert all(r["model_pct_of_peak"] < 15.0 for r in held), held  # the target
    assert all(r["rmse_model"] < min(r["rmse_first_order"], r["rmse_two_tau"]) for r in held)
    assert res.failed == 0


@pytest.mark.heavy
def test_isometric_runs_alone_say_their_isotonic_prediction_rests_on_unconstrained_rigidities(coated):
    res = fit_thermal(coated, list(_runs("isometric").values()), predict=list(_runs("isotonic").values()),
                      mechanisms_spec=[GLASS_NATURAL])  # fmt: skip
    line = res.first_line()
    assert (
        "rest on material.bending_rigidity and material.torsional_rigidity, which no fitted record constrained" in line
    )
    held = [r for r in res.summary.runs if r["role"] == "predict"]
    assert {r["held"] for r in held} == {"across tests"} and not any("rmse_first_order" in r for r in held)
    # The scene's rigidities (a third of the muscle's) let 10 g pull the heated coil through a
    # limit point: each such run is named as a sign that the parameters are not the muscle's.
    folded = [r["run"] for r in held if f"{r['run']} passes a limit point" in line]
    assert folded and all("not the muscle's" in line.split(f"{run} passes a limit point")[1][:200] for run in folded)
    assert line.startswith("fit-thermal: FAILED")  # its samples past the limit point


@pytest.mark.heavy
def test_isotonic_runs_alone_keep_the_scenes_rigidities_and_say_so(coated):
    res = fit_thermal(coated, list(_runs("isotonic").values()), predict=list(_runs("isometric").values()),
                      mechanisms_spec=[GLASS_NATURAL])  # fmt: skip
    assert "material.bending_rigidity" not in res.params  # one kind of test does not fix the compliance
    loose = "material.bending_rigidity and material.torsional_rigidity"
    assert f"the isometric predictions rest on {loose}, which no fitted record constrained" in res.first_line()
