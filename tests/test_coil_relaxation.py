"""The relaxing stored twist carried in time in a coiled muscle (the specification, section 16,
"In a coil"): the elastic limit, the sweeps against an independent step-by-step loop, the fully
relaxed limit against the one-phase case A, and the first-order change of a short hold."""

from __future__ import annotations

import numpy as np
import pytest

from tcpa.effects.twist_relaxation import relaxation_time, relaxed_step
from tcpa.errors import InputError
from tcpa.physics.model import build_model
from tcpa.scene import load_scene
from tcpa.solver import equilibrium
from tcpa.thermal.response import run
from tcpa.thermal.state import STATE_TOL, twist_scale


def _coil(**values):
    """The DMA coil without its coupling (so case A is its fully relaxed limit), held at a
    prescribed fibre temperature, relaxing with t_r given at the reference temperature."""
    sc = load_scene("configs/dma.toml")
    base = {
        "model.coupling": 0,
        "actuation.input": "temperature",
        "actuation.profile": "step",
        "actuation.offset": sc.material.T_ref,
        "actuation.amplitude": 0.0,
        "actuation.t_on": 0.0,
        "actuation.duration": 10.0,
        "actuation.steps": 201,
        "material.relaxation_temperature": sc.material.T_ref,
        "material.relaxation_energy": 1.0e5,
    }
    return sc.with_values({**base, **values})


def test_an_endless_relaxation_time_is_the_elastic_run():
    elastic = _coil(**{"actuation.amplitude": 40.0})
    relaxing = elastic.with_values({"model.twist_relaxation": True, "material.relaxation_time": 1e300})
    a, b = run(elastic), run(relaxing)
    assert "rest_state" not in a and b["state_sweeps"] == 1
    for k in ("strain", "force"):
        np.testing.assert_allclose(b[k], a[k], rtol=1e-12, atol=0)
    assert np.array_equal(a["status"], b["status"])
    assert np.all(b["rest_state"]["tau_0"] == build_model(relaxing).rest.tau_0)


@pytest.mark.parametrize("load", ["isobaric", "isometric"])
def test_the_sweeps_are_the_step_by_step_path(load):
    """An independent loop: one equilibrium per step at its state, then the exact step."""
    sc = _coil(
        **{
            "model.twist_relaxation": True,
            "material.relaxation_time": 3.0,
            "actuation.amplitude": 30.0,
            "actuation.t_on": 2.0,
            "actuation.load": load,
            "actuation.strain": 0.05,
        }
    )
    res = run(sc)
    assert np.all(res["status"] == 0)
    model = build_model(sc)
    m = sc.material
    s = float(model.rest.tau_0)
    t, T = res["time"], res["temperature"]
    held = sc.with_values({"boundary.axial": "force" if load == "isobaric" else "displacement"})
    states, out = [], []
    for k in range(t.size):
        kw = {"force": sc.actuation.force} if load == "isobaric" else {"strain": sc.actuation.strain}
        r = equilibrium(held, T[k], rest_state={"tau_0": s}, **kw)
        assert r.converged
        states.append(s)
        out.append(float(r.strain if load == "isobaric" else r.force))
        if k + 1 < t.size:
            t_r = relaxation_time(T[k], m.relaxation_time, m.relaxation_energy, m.relaxation_temperature)
            s = float(relaxed_step(s, r.twist, t[k + 1] - t[k], t_r))
    states = np.array(states)
    assert states[-1] < states[0] - 1.0  # it relaxed by more than 1 rad/m
    tol = 1e3 * STATE_TOL * twist_scale(model)  # the accepted defects add over the steps
    np.testing.assert_allclose(res["rest_state"]["tau_0"], states, rtol=0, atol=tol)
    key = "strain" if load == "isobaric" else "force"
    np.testing.assert_allclose(res[key], out, rtol=1e-7)


def test_fully_relaxed_is_the_one_phase_case_without_stored_twist():
    sc = _coil(**{"model.twist_relaxation": True, "material.relaxation_time": 0.05, "actuation.load": "isobaric"})
    res = run(sc)
    assert np.all(res["status"] == 0)
    model = build_model(sc)
    C = float(model.rigidities(sc.material.T_ref)["C"])
    tau_00 = sc.geometry.initial_internal_twist
    one_phase = sc.with_values(
        {
            "model.twist_relaxation": False,
            "model.torsion": "A",
            "material.torsional_rigidity": C,
            "material.amorphous_rigidity_slope": 0.0,  # compared at T_ref: no softening needed
            "geometry.initial_internal_twist": 0.0,
            "boundary.end_rotation": tau_00 * sc.coil.fiber_length,
            "boundary.axial": "force",
        }
    )
    r = equilibrium(one_phase, sc.material.T_ref, force=sc.actuation.force)
    assert r.converged
    # 10 s against t_r = 0.05 s: the mismatch is gone to far below the solver's tolerance.
    np.testing.assert_allclose(res["strain"][-1], r.strain, rtol=0, atol=1e-8)  # the solver's tolerance
    np.testing.assert_allclose(res["twist"][-1], r.twist, rtol=1e-8)
    np.testing.assert_allclose(res["rest_state"]["tau_0"][-1], res["twist"][-1], rtol=1e-9)
    # ... and not at the start, where the stored twist still holds the coil elsewhere.
    assert abs(res["strain"][0] - r.strain) > 1e-3


def test_a_short_hold_moves_the_state_to_first_order():
    t_r = 1e4  # 10 s of it: dt/t_r = 1e-3 in all
    sc = _coil(**{"model.twist_relaxation": True, "material.relaxation_time": t_r})
    res = run(sc)
    s = res["rest_state"]["tau_0"]
    predicted = np.concatenate([[0.0], np.cumsum((res["twist"][:-1] - s[:-1]) * np.diff(res["time"]) / t_r)])
    change = s - s[0]
    assert abs(change[-1]) > 1e-3
    np.testing.assert_allclose(change, predicted, rtol=2e-3, atol=1e-12)


def test_a_rest_state_the_scene_does_not_carry_is_refused():
    sc = _coil()
    with pytest.raises(InputError, match=r"rest_state\['tau_0'\].*carried: none"):
        equilibrium(sc.with_values({"boundary.axial": "force"}), 25.0, force=0.5, rest_state={"tau_0": 1.0})


def test_the_closed_loop_refuses_a_state_it_does_not_carry():
    from tcpa.thermal.control import control

    sc = _coil(**{"model.twist_relaxation": True, "actuation.input": "power"})
    with pytest.raises(InputError, match="twist_relaxation: the closed loop does not carry the state tau_0"):
        control(sc, 0.05, kp=1.0)


def test_simulate_actuation_reports_the_state(tmp_path):
    from tcpa.stages.actuation import simulate_actuation

    sc = _coil(**{"model.twist_relaxation": True, "material.relaxation_time": 3.0, "actuation.amplitude": 30.0})
    res = simulate_actuation(sc)
    assert res.status == "ok"
    s = res.arrays["rest_state"]["tau_0"]
    assert res.content["state_tau_0"].units == "rad/m"
    assert res.summary.metrics["state_tau_0_change_rad_per_m"] == pytest.approx(s[-1] - s[0])
    assert s[-1] < s[0]  # heated, the amorphous rest twist relaxes toward the present twist


def test_a_spectrum_in_a_coil_is_its_terms_step_by_step():
    """Two populations, each relaxing toward the present twist in its own time, their couple one
    phase's at the weighted rest twist: the sweeps against an independent loop of the terms."""
    w_2, lam = 0.4, 0.1
    sc = _coil(
        **{
            "model.twist_relaxation": True,
            "material.relaxation_time": 3.0,
            "material.relaxation_weight_2": w_2,
            "material.relaxation_ratio_2": lam,
            "actuation.amplitude": 30.0,
            "actuation.t_on": 2.0,
            "actuation.load": "isobaric",
        }
    )
    res = run(sc)
    assert np.all(res["status"] == 0)
    model = build_model(sc)
    m = sc.material
    modes = np.full(2, float(model.rest.tau_0))
    t, T = res["time"], res["temperature"]
    held = sc.with_values({"boundary.axial": "force"})
    used, strain = [], []
    for k in range(t.size):
        s = (1 - w_2) * modes[0] + w_2 * modes[1]
        r = equilibrium(held, T[k], force=sc.actuation.force, rest_state={"tau_0": s})
        used.append(s)
        strain.append(float(r.strain))
        if k + 1 < t.size:
            t_r = relaxation_time(T[k], m.relaxation_time, m.relaxation_energy, m.relaxation_temperature)
            dt = t[k + 1] - t[k]
            modes = np.array([relaxed_step(modes[0], r.twist, dt, t_r), relaxed_step(modes[1], r.twist, dt, lam * t_r)])
    tol = 1e3 * STATE_TOL * twist_scale(model)
    np.testing.assert_allclose(res["rest_state"]["tau_0"], used, rtol=0, atol=tol)
    np.testing.assert_allclose(res["strain"], strain, rtol=1e-7)
    one = run(sc.with_values({"material.relaxation_weight_2": 0.0}))
    assert np.max(np.abs(res["strain"] - one["strain"])) > 1e-4  # the fast term relaxes sooner


def test_a_spectrum_of_equal_times_in_a_coil_is_one_term():
    sc = _coil(**{"model.twist_relaxation": True, "material.relaxation_time": 3.0, "actuation.amplitude": 30.0})
    one = run(sc)
    two = run(sc.with_values({"material.relaxation_weight_2": 0.4, "material.relaxation_ratio_2": 1.0}))
    np.testing.assert_allclose(two["rest_state"]["tau_0"], one["rest_state"]["tau_0"], rtol=1e-12)
    np.testing.assert_allclose(two["strain"], one["strain"], rtol=1e-12)


def test_repeated_pulses_ratchet_only_when_the_stored_twist_relaxes():
    from tcpa.stages.actuation import simulate_actuation

    pulses = {
        "actuation.input": "power",
        "actuation.profile": "square",
        "actuation.amplitude": 1.2,
        "actuation.offset": 0.0,
        "actuation.period": 40.0,
        "actuation.duty": 0.5,
        "actuation.duration": 200.0,
        "actuation.steps": 801,
        "actuation.load": "isobaric",
        "material.relaxation_time": 50.0,
    }
    elastic = simulate_actuation(_coil(**pulses))
    relaxing = simulate_actuation(_coil(**pulses, **{"model.twist_relaxation": True}))
    e, r = elastic.summary.metrics, relaxing.summary.metrics
    # From the second cycle on the thermal cycle nearly repeats: the elastic muscle nearly returns
    # to one state (what is left is the thermal cycle settling), the relaxing one ratchets.
    assert r["strain_drift_per_cycle"] < -1e-4
    assert abs(e["strain_drift_per_cycle"]) < 0.1 * abs(r["strain_drift_per_cycle"])
    starts = relaxing.content["cycle_start_strain"].data
    assert starts.size == 6 and np.all(np.diff(starts[1:]) < 0)


def test_fit_thermal_simulates_a_record_with_the_state_carried():
    """fit-thermal's simulation of a record is the time stage's run: with the relaxation on, the
    state is carried there too (an isotonic record's strain, the held input a temperature)."""
    from pathlib import Path

    from tcpa.thermal.identify import simulate
    from tcpa.thermal.records import Record

    sc = _coil(**{"model.twist_relaxation": True, "material.relaxation_time": 3.0, "actuation.load": "isobaric"})
    t = np.linspace(0.0, 10.0, 201)
    u = np.where(t >= 2.0, 55.0, 25.0)
    rec = Record(Path("synthetic.csv"), t, u, "temperature", "temperature_C", {"strain": np.zeros_like(t)})
    got = simulate(sc, rec)["strain"]
    np.testing.assert_allclose(got, run(sc, t=t, u=u)["strain"], rtol=1e-12)
    elastic = simulate(sc.with_values({"model.twist_relaxation": False}), rec)["strain"]
    assert np.max(np.abs(got - elastic)) > 1e-3


@pytest.mark.heavy
def test_fit_thermal_fits_the_relaxation_of_a_muscle_that_trains(tmp_path):
    """SYNTHETIC isometric runs of the coated thread whose stored twist relaxes: at 3-4 W the
    held force does not come back after switch-off. Fitted on 1 and 3 W with the relaxation
    time free (section 16), fit-thermal recovers it and predicts 2 and 4 W far better than the
    elastic model and the baselines fitted on the same runs."""
    from tcpa.io.paths import configs_dir
    from tcpa.stages.fit_thermal import fit_thermal
    from tcpa.testing.synthetic import SYNTHETIC_COATED_RELAXING, coated_relaxing_csv

    runs = {P: coated_relaxing_csv(configs_dir(), P, tmp_path / f"run-{P:g}W.csv", 70 + i)
            for i, P in enumerate((1.0, 2.0, 3.0, 4.0))}  # fmt: skip
    assert runs[1.0].read_text().startswith("# SYNTHETIC")
    free = {
        "geometry.initial_internal_twist": [0.0, 3000.0],
        "material.bending_rigidity_slope": [-3.7e-8, 0.0],
        "material.amorphous_rigidity_slope": [-7e-9, 0.0],
    }
    base = load_scene("configs/coated-thread.toml")

    def fit(scene):
        return fit_thermal(scene, [runs[1.0], runs[3.0]], predict=[runs[2.0], runs[4.0]], mechanisms_spec="all")

    relaxing = fit(base.with_values({"model.twist_relaxation": True,
                                     "fit.free": {**free, "material.relaxation_time": [10.0, 1e5]}}))  # fmt: skip
    elastic = fit(base.with_values({"fit.free": free}))
    p, u = relaxing.params, relaxing.summary.uncertainty
    t_r = SYNTHETIC_COATED_RELAXING["material.relaxation_time"]
    assert abs(p["material.relaxation_time"] - t_r) <= max(0.1 * t_r, 2 * u["material.relaxation_time"])
    rows = {r["run"]: r for r in relaxing.summary.runs}
    rows_e = {r["run"]: r for r in elastic.summary.runs}
    hot = "run-4W (4 W)"
    assert rows[hot]["model_pct_of_peak"] < 10.0
    assert rows[hot]["model_pct_of_peak"] < 0.5 * min(
        rows[hot]["first_order_pct_of_peak"], rows[hot]["two_tau_pct_of_peak"]
    )
    assert rows_e[hot]["model_pct_of_peak"] > 3 * rows[hot]["model_pct_of_peak"]
