"""fit-fiber on a whole free-end record whose stored twist relaxes (the specification, section
16): the SYNTHETIC records of tcpa.testing.fiber_records.relaxing_record_csv (a first heating to
95 C held 30 min, three cycles 25-100 C at 0.4 C/s, the camera 8 s ahead of the fibre; made with
SYNTHETIC_RELAXATION) fitted over every cycle and both branches, the relaxing mechanism chosen
by AIC over the elastic ones, its parameters recovered, the training and drift it makes beside
the measured ones, and a second fibre's whole record predicted from its inserted twist and its
own history (issue targets: within 10 % or 2 sigma; within 5 % of its span)."""

import pytest
from conftest import CONFIGS

import tcpa
from tcpa.io.paths import configs_dir, experiments_dir
from tcpa.stages.fit_fiber import fit_fiber
from tcpa.testing.fiber_records import RELAXING_RECORDS, SYNTHETIC_RELAXATION, relaxing_record_csv

WHOLE = dict(cycles="all", branches="both", zero="none")


def test_the_shipped_relaxing_records_are_the_generators(tmp_path):
    for i, rec in enumerate(RELAXING_RECORDS):
        name = f"synthetic-relaxing-{rec[0]}.csv"
        made = relaxing_record_csv(configs_dir(), tmp_path / name, i)
        assert made.read_text() == (experiments_dir() / name).read_text() and made.read_text().startswith("# SYNTHETIC")


@pytest.fixture(scope="module")
def whole():
    scene = tcpa.load_scene(CONFIGS / "fiber-free-end.toml")
    other = tcpa.load_scene(CONFIGS / "fiber-free-end-96.toml")
    return fit_fiber(
        scene,
        experiments_dir() / "synthetic-relaxing-260.csv",
        predict=[(other, experiments_dir() / "synthetic-relaxing-96.csv")],
        **WHOLE,
    )


@pytest.mark.heavy
def test_the_whole_record_chooses_the_relaxation_and_recovers_it(whole):
    s = whole.summary
    chosen = [m for m in s.mechanisms if m["chosen"] == "yes"]
    assert [m["mechanism"] for m in chosen] == ["linear + lag + relaxation"]
    elastic = [m for m in s.mechanisms if "relaxation" not in m["mechanism"]]
    assert min(m["delta_aic"] for m in elastic) > 1000  # the data prefer it decisively
    p, u = whole.params, s.uncertainty
    truth = {
        "material.relaxation_time": SYNTHETIC_RELAXATION["material.relaxation_time"],  # at 100 C, the top
        "material.relaxation_energy": SYNTHETIC_RELAXATION["material.relaxation_energy"],
        "torsion_test.initial_internal_twist": 12.0,
        "material.amorphous_rigidity_slope": -2.63e-7,
        "model.softening_lag": 8.0,
    }
    assert p["material.relaxation_temperature"] == 100.0
    for name, v in truth.items():
        assert abs(p[name] - v) <= max(0.1 * abs(v), 2 * u[name]), name
    assert chosen[0]["pct_of_range"] < 1.0  # the noise is 0.4 % of the range


@pytest.mark.heavy
def test_the_training_and_drift_it_makes_are_the_measured_ones(whole):
    s = whole.summary
    t = s.training
    assert t["hold_s"] > 1700 and t["permanent_pct_of_range"] < -100  # more than the range, for good
    assert t["permanent_rad_model"] == pytest.approx(t["permanent_rad"], rel=0.02)
    for row in s.drift[1:]:  # each later cycle: a few percent more
        assert -5.0 < row["drift_pct_of_range"] < -1.0
        assert row["drift_rad_model"] == pytest.approx(row["drift_rad"], rel=0.15, abs=0.003)


@pytest.mark.heavy
def test_another_fibre_is_predicted_from_its_inserted_twist_and_its_own_history(whole):
    (pred,) = whole.summary.predictions
    assert pred["pct_of_range"] < 5.0  # the target on SYNTHETIC records
    assert pred["tau_00_rad_per_m"] == pytest.approx(12.0 * 96 / 260, rel=0.01)


@pytest.mark.heavy
def test_aic_chooses_between_one_arrhenius_law_and_wlf_above_a_transition(whole, tmp_path):
    rows = {m["mechanism"]: m for m in whole.summary.mechanisms}
    arr, wlf = rows["linear + lag + relaxation"], rows["linear + lag + relaxation (WLF)"]
    # Arrhenius data: the WLF branch goes above the record (its transition at the top) and pays
    # its one parameter more.
    assert arr["chosen"] == "yes" and "relaxation_glass_temperature" in wlf["at_bound"]
    assert wlf["delta_aic"] == pytest.approx(2.0, abs=0.5)
    # WLF data (a transition at 90 C): over 25-100 C a steeper Arrhenius law does as well, and
    # AIC keeps the simpler law; the WLF branch is within 2 of it.
    made = relaxing_record_csv(
        configs_dir(), tmp_path / "wlf.csv", 0,
        relaxation={"material.relaxation_glass_temperature": 90.0, "material.relaxation_time": 1e5},
    )  # fmt: skip
    res = fit_fiber(tcpa.load_scene(CONFIGS / "fiber-free-end.toml"), made, **WHOLE)
    rows = {m["mechanism"]: m for m in res.summary.mechanisms}
    arr, wlf = rows["linear + lag + relaxation"], rows["linear + lag + relaxation (WLF)"]
    assert wlf["rmse_rad"] <= arr["rmse_rad"] * 1.001 and abs(wlf["delta_aic"] - arr["delta_aic"]) <= 2.5
    assert min(arr["pct_of_range"], wlf["pct_of_range"]) < 1.0


#: The SYNTHETIC two-term law (section 16, "a spectrum of two terms"): 40 % of the amorphous
#: share relaxing 33 times faster than the rest.
TWO_TERMS = {"material.relaxation_weight_2": 0.4, "material.relaxation_ratio_2": 0.03}


@pytest.fixture(scope="module")
def two_terms(tmp_path_factory):
    d = tmp_path_factory.mktemp("two_terms")
    a = relaxing_record_csv(configs_dir(), d / "two-terms-260.csv", 0, relaxation=TWO_TERMS)
    b = relaxing_record_csv(configs_dir(), d / "two-terms-96.csv", 1, relaxation=TWO_TERMS)
    assert a.read_text().startswith("# SYNTHETIC")
    scene = tcpa.load_scene(CONFIGS / "fiber-free-end.toml")
    other = tcpa.load_scene(CONFIGS / "fiber-free-end-96.toml")
    return fit_fiber(scene, a, predict=[(other, b)], **WHOLE)


@pytest.mark.heavy
def test_a_spectrum_of_two_terms_is_chosen_and_recovered(two_terms):
    s = two_terms.summary
    rows = {m["mechanism"]: m for m in s.mechanisms}
    chosen = [m["mechanism"] for m in s.mechanisms if m["chosen"] == "yes"]
    assert chosen == ["linear + lag + relaxation (2 terms)"]
    one = rows["linear + lag + relaxation"]
    assert one["pct_of_range"] > 3.0 and one["delta_aic"] > 1000  # one term misses the training's shape
    assert rows[chosen[0]]["pct_of_range"] < 1.0
    p, u = two_terms.params, s.uncertainty
    truth = {**TWO_TERMS, "material.relaxation_time": 800.0, "material.relaxation_energy": 2.0e5}
    for name, v in truth.items():
        assert abs(p[name] - v) <= max(0.1 * abs(v), 2 * u[name]), name
    (pred,) = s.predictions
    assert pred["pct_of_range"] < 5.0


@pytest.mark.heavy
def test_one_term_data_keep_one_term(whole):
    rows = {m["mechanism"]: m for m in whole.summary.mechanisms}
    two = rows["linear + lag + relaxation (2 terms)"]
    one = rows["linear + lag + relaxation"]
    assert one["chosen"] == "yes" and two["chosen"] != "yes"
    assert two["delta_aic"] > -2.0  # nothing to gain from the second term's two parameters
