"""Joule records made like real ones, identified with a temperature that stays physical, beside
baselines fitted as carefully as the model.

Baselines are checked on records each one generates (closed-form responses of
tcpa.thermal.baselines, with noise): their parameters are recovered to 1 %, on long records and
on records that end soon after switch-off. The model is checked on SYNTHETIC records made by
the model (tcpa.testing.synthetic.joule_csv) like the real ones: power on from 10 s to 40 s,
0.2 s sampling, a record ending 12 s or 60 s after switch-off, a force that grows faster than
the power (glass transition, SYNTHETIC_JOULE) or slower (linear law: the loss grows with the
temperature); fitted on one power, the others predicted."""

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import CONFIGS
from typer.testing import CliRunner

import tcpa
from cli.main import app
from tcpa.stages.fit_thermal import fit_thermal
from tcpa.testing.synthetic import SYNTHETIC_JOULE, joule_csv
from tcpa.thermal import identify as I
from tcpa.thermal.baselines import fit_baseline, simulate_linear, simulate_two_tau
from tcpa.thermal.records import Record

runner = CliRunner()
LINEAR_TRUTH = {
    "model.softening_law": "linear",
    "material.amorphous_rigidity_slope": -8.0e-8,
    "material.bending_rigidity_slope": -3.0e-7,
}
LAWS = {
    "faster than the power": (SYNTHETIC_JOULE, I.Mechanism("glass_transition", "natural", False)),
    "slower than the power": (LINEAR_TRUTH, I.Mechanism("linear", "natural", False)),
}
POWERS = (0.1, 0.2, 0.3, 0.4)


def _record(t, P, y, noise, t_on, t_off):
    return Record(
        path=Path("synthetic.csv"),
        time=t,
        input=P,
        kind="power",
        input_column="power_W",
        values={"force_change": y},
        noise={"force_change": noise},
        t_on=t_on,
        t_off=t_off,
    )


def _step(power, after_off, dt=0.2, t_on=10.0, t_off=40.0):
    t = np.arange(0.0, t_off + after_off + dt / 2, dt)
    return t, np.where((t >= t_on) & (t < t_off), power, 0.0)


def test_two_tau_response_is_the_closed_form():
    t, P = _step(2.0, 60.0)
    y = simulate_two_tau(t, P, 0.1, 0.05, 0.01, 4.0, 1.5)
    ss = 0.05 * 2 + 0.01 * 4
    on = (t > 10.0) & (t <= 40.0)
    np.testing.assert_allclose(y[on], 0.1 + ss * (1 - np.exp(-(t[on] - 10.0) / 4.0)), rtol=1e-12)
    top = 0.1 + ss * (1 - math.exp(-30.0 / 4.0))
    off = t > 40.0
    np.testing.assert_allclose(y[off], 0.1 + (top - 0.1) * np.exp(-(t[off] - 40.0) / 1.5), rtol=1e-10)
    np.testing.assert_allclose(simulate_linear(t, P, 0.0, 0.3, 5.0), simulate_two_tau(t, P, 0.0, 0.3, 0.0, 5.0, 5.0))


@pytest.mark.parametrize("after_off", [12.0, 60.0])
def test_each_baseline_recovers_the_records_it_makes(after_off):
    rng = np.random.default_rng(4)
    # First order: one power.
    t, P = _step(2.0, after_off)
    y = simulate_linear(t, P, 0.0, 0.035, 6.0)
    fit = fit_baseline([_record(t, P, y + rng.normal(0, 5e-4, t.size), 5e-4, 10.0, 40.0)], "force_change", 13.0)
    assert fit.params["K"] == pytest.approx(0.035, rel=0.01) and fit.params["tau_s"] == pytest.approx(6.0, rel=0.01)
    assert not fit.at_bound
    # Two time constants, gain quadratic in power: three powers fitted at once.
    recs = []
    for power in (1.0, 2.0, 3.0):
        t, P = _step(power, after_off)
        y = simulate_two_tau(t, P, 0.0, 0.03, 0.004, 8.0, 3.0)
        recs.append(_record(t, P, y + rng.normal(0, 2e-4, t.size), 2e-4, 10.0, 40.0))
    fit = fit_baseline(recs, "force_change", 13.0, "two-tau")
    truth = {"K1": 0.03, "K2": 0.004, "tau_heat_s": 8.0, "tau_cool_s": 3.0}
    for k, v in truth.items():
        assert fit.params[k] == pytest.approx(v, rel=0.01), (k, fit.params)
    # One power cannot tell a quadratic gain: K2 is held at zero and the note says why.
    one = fit_baseline(recs[:1], "force_change", 13.0, "two-tau")
    assert one.params["K2"] == 0.0 and any("two powers" in n for n in one.notes) and one.k == 3


def test_a_baseline_on_its_bound_is_a_finding():
    # An instantaneous response: the first order's time constant can only reach the sampling
    # interval, which the fit reports instead of a time constant of 1e-18 s.
    t, P = _step(2.0, 12.0)
    y = np.where(P > 0, 0.07 * P, 0.0)
    fit = fit_baseline([_record(t, P, y, 1e-3, 10.0, 40.0)], "force_change", 13.0)
    assert fit.params["tau_s"] == pytest.approx(0.2, rel=1e-3)
    assert fit.at_bound == ["tau_s"] and "sampling interval" in fit.notes[0]


@pytest.fixture(scope="module")
def joule():
    return tcpa.load_scene(CONFIGS / "joule.toml")


@pytest.mark.heavy
@pytest.mark.parametrize("after_off", [12.0, 60.0])
@pytest.mark.parametrize("growth", list(LAWS))
def test_like_real_records_fit_one_power_predict_the_others(joule, tmp_path, growth, after_off):
    values, mech = LAWS[growth]
    truth = joule.with_values(values)
    paths = {
        P: joule_csv(truth, P, tmp_path / f"{P:g}.csv", seed=30 + i, t_on=10, t_off=40, after_off_s=after_off, dt_s=0.2)
        for i, P in enumerate(POWERS)
    }
    res = fit_thermal(joule, paths[0.2], predict=[paths[P] for P in POWERS if P != 0.2], mechanisms_spec=[mech])
    rows = {float(r["run"].split("(")[1].split(" ")[0]): r for r in res.summary.runs}
    gain = [rows[P]["peak"] / P for P in POWERS]
    assert (gain[-1] > gain[0]) == (growth == "faster than the power")  # the combination is what it says
    assert res.failed == 0
    held = [rows[P] for P in POWERS if P != 0.2]
    for r in held:
        assert r["rmse_model"] < r["rmse_first_order"], r
        assert r["hottest_C"] < joule.material.anneal_temperature
    assert all(rows[P]["model_pct_of_peak"] <= 8.0 for P in (0.3, 0.4))
    assert sum(r["rmse_model"] < r["rmse_two_tau"] for r in held) >= 2


@pytest.mark.heavy
def test_the_fit_stays_below_the_annealing_temperature(joule, tmp_path):
    # An annealing temperature 5 C below the hottest at 0.4 W of a muscle that loses the
    # correlation's own heat (h_scale 1, so the bound of the scale, the correlations' spread,
    # leaves room): the fit must keep every run, the held-out 0.4 W included, below it.
    joule = joule.with_values({"actuation.h_scale": 1.0})
    truth = joule.with_values(SYNTHETIC_JOULE)
    paths = {P: joule_csv(truth, P, tmp_path / f"{P:g}.csv", seed=40 + i, t_on=10, t_off=40, after_off_s=12, dt_s=0.2)
             for i, P in enumerate((0.2, 0.4))}  # fmt: skip
    rec = I_read(paths[0.4], truth)
    T_true, _ = I.thermal_path(truth.with_values({"actuation.input": rec.kind}), rec.time, rec.input)
    limit = round(float(np.max(T_true))) - 5.0
    low = joule.with_values({"material.anneal_temperature": limit})
    mech = I.Mechanism("glass_transition", "natural", False)
    fit = I.fit_mechanism(low, [I_read(paths[0.2], low)], mech, held=[I_read(paths[0.4], low)])
    # A hard bound on the loss, not a penalty: every run at or below the limit, the loss at the bound.
    assert fit.hottest_C <= limit + 1e-6 and fit.constraint_active and fit.admissible
    assert fit.constraint.startswith("actuation.h_scale >= ") and "actuation.h_scale" in fit.at_bound
    bound = float(fit.constraint.split(">= ")[1].split(" ")[0])
    assert fit.params["actuation.h_scale"] == pytest.approx(bound, rel=1e-3)
    free = I.fit_mechanism(joule, [I_read(paths[0.2], joule)], mech, held=[I_read(paths[0.4], joule)])
    assert free.hottest_C > limit + 5 and not free.constraint_active  # unconstrained, it goes where the data say
    assert free.constraint == "" and free.admissible


def test_the_loss_bound_is_the_least_loss_that_keeps_the_runs_below_the_limit(joule, tmp_path):
    """tcpa.thermal.identify.loss_bound against an independent scan of the thermal path: below
    the bound a run passes the limit, at it none does; no value of the bounds that does, said."""
    truth = joule.with_values({**SYNTHETIC_JOULE, "actuation.convection": "natural"})
    path = joule_csv(truth, 0.4, tmp_path / "p.csv", seed=7, t_on=10, t_off=40, after_off_s=12, dt_s=0.2)
    rec = I_read(path, truth)

    def hottest(h):
        T, _ = I.thermal_path(
            truth.with_values({"actuation.h_scale": h, "actuation.input": rec.kind}), rec.time, rec.input
        )
        return float(np.max(T))

    limit = 0.5 * (hottest(0.5) + hottest(2.0))
    q, text, ok = I.loss_bound(truth, [rec], "actuation.h_scale", np.log(0.5), np.log(2.0), True, limit)
    h = float(np.exp(q))
    assert ok and hottest(h) <= limit < hottest(h * (1 - 1e-6)) and f"{h:.4g}" in text
    q, text, ok = I.loss_bound(truth, [rec], "actuation.h_scale", np.log(0.5), np.log(2.0), True, hottest(2.0) - 1)
    assert not ok and q == np.log(2.0) and text.startswith("no admissible fit: even at actuation.h_scale = 2")
    assert I.loss_bound(truth, [rec], "actuation.h_scale", 0.5, 2.0, False, hottest(0.5) + 1) == (0.5, "", True)


def I_read(path, scene):
    from tcpa.thermal.records import read_record

    return read_record(path, scene)


def test_never_ok_past_melting(tmp_path):
    # 4 W on the Joule muscle: the fibre passes 260 C. The steps there carry status 8 and the
    # stage fails its first line (exit 3), naming the reason.
    out = tmp_path / "hot.h5"
    args = ["simulate-actuation", str(CONFIGS / "joule.toml"), "--set", "actuation.amplitude=4", "-o", str(out)]
    r = runner.invoke(app, args)
    assert r.exit_code == 3, r.output
    first = r.output.splitlines()[0]
    assert not first.startswith("simulate-actuation: ok") and "outside the material" in first
    import h5py

    with h5py.File(out) as f:
        T, status = f["temperature"][()], f["status"][()]
    assert (status[T > 260.0] == 8).all() and (T > 260.0).any()
    r = runner.invoke(app, [*args, "--allow-partial", "--overwrite"])
    assert r.exit_code == 0


def test_a_design_heated_past_its_anneal_is_not_ok(tmp_path):
    # A task heated to 190 C (past nylon 6,6's 180 C anneal): every design point carries
    # status 8, no design is recommended, the first line says why, and the target is not met (exit 1).
    args = [
        "design",
        str(CONFIGS / "joule.toml"),
        "--stroke",
        "0.05",
        "--load",
        "0.2",
        "--si",
        "2:6:5",
        "--pd",
        "1:2:4",
    ]
    r = runner.invoke(app, [*args, "--max-temperature", "190", "-o", str(tmp_path / "hot.h5")])
    assert r.exit_code == 1, r.output
    first = r.output.splitlines()[0]
    assert first.startswith("design: done (0 of 20 designs with an equilibrium: 20 outside the material")
    assert "past the fibre's annealing temperature (material.anneal_temperature = 180 C)" in first
    assert "recommended" not in r.output and "allow-partial" not in r.output
    r = runner.invoke(app, [*args, "--max-temperature", "150", "-o", str(tmp_path / "ok.h5")])
    assert r.exit_code == 0, r.output


def test_a_coating_adds_its_share_of_the_heat_capacity(joule):
    # C_th = m (c + f/(1-f) c_coat), m the fibre's mass: a quarter of silver (235 J/(kg K)) on
    # nylon (1700) adds 235/3 J/(kg K) of the fibre's mass.
    from tcpa.thermal.lumped import lumped_for

    m = joule.material.density * joule.fiber_area * joule.geometry.fiber_length
    bare = lumped_for(joule).C_th
    coated = lumped_for(joule.with_values({"actuation.coating_mass_fraction": 0.25})).C_th
    assert bare == pytest.approx(m * 1700.0, rel=1e-12)
    assert coated == pytest.approx(m * (1700.0 + 235.0 / 3.0), rel=1e-12)


@pytest.mark.heavy
def test_no_admissible_fit_is_said_on_the_first_line(joule, tmp_path):
    # Annealed at 30 C: even at the correlation's largest scale the 0.2 W run heats its fibre
    # past it, so no fit within the bounds is admissible; the first line says so (FAILED).
    truth = joule.with_values(SYNTHETIC_JOULE)
    path = joule_csv(truth, 0.2, tmp_path / "p.csv", seed=3, t_on=10, t_off=40, after_off_s=12, dt_s=0.2)
    cold = joule.with_values({"material.anneal_temperature": 30.0})
    res = fit_thermal(cold, path, mechanisms_spec=[I.Mechanism("linear", "natural", False)])
    first = res.first_line()
    top = I.correlation_scale(cold)[1]  # the scale's bound: the published correlations' spread
    assert (
        first.startswith("fit-thermal: FAILED (")
        and f"no admissible fit: even at actuation.h_scale = {top:.4g}" in first
    )
    assert "past its annealing temperature 30 C" in first
    with pytest.raises(tcpa.SceneError, match="material.anneal_temperature = 30 C: a glass transition"):
        fit_thermal(cold, path, mechanisms_spec=[I.Mechanism("glass_transition", "natural", False)])
