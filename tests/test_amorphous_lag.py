"""The amorphous modulus lags the temperature on the relaxation's shift (the specification,
section 16, "the heating rate"): its limits (off; a shift of one is the softening lag of the
amorphous group), its path against an independent ODE solve, and the groups it reaches."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tcpa.effects.amorphous_lag import lag_time, structural_path
from tcpa.physics.model import build_model
from tcpa.scene import load_scene
from tcpa.solver import equilibrium
from tcpa.thermal.lumped import ramp_fraction
from tcpa.thermal.response import run


def _ramp(**values):
    """The DMA coil held isometric while its fibre temperature is ramped 25 -> 60 C in 10 s."""
    sc = load_scene("configs/dma.toml")
    base = {
        "actuation.input": "temperature",
        "actuation.profile": "ramp",
        "actuation.offset": 25.0,
        "actuation.amplitude": 3.5,
        "actuation.t_on": 0.0,
        "actuation.duration": 10.0,
        "actuation.steps": 401,
        "actuation.load": "isometric",
        "actuation.strain": 0.05,
        "material.relaxation_time": 800.0,
        "material.relaxation_temperature": 100.0,
        "material.relaxation_energy": 1.0e5,
    }
    return sc.with_values({**base, **values})


def test_off_is_the_equilibrium_law():
    sc = _ramp()
    assert "amorphous_lag" not in [e.name for e in build_model(sc).effects]
    assert "rest_state" not in run(sc)


def test_a_shift_of_one_is_the_softening_lag_of_the_amorphous_group():
    flat = {"material.relaxation_energy": 1e-12, "model.softening": ["amorphous"]}
    lagged = run(_ramp(**flat, **{"model.amorphous_lag": 2.0}))
    reference = run(_ramp(**flat, **{"model.softening_lag": 2.0}))
    np.testing.assert_allclose(lagged["rest_state"]["T_amorphous"], reference["temperature_eff"], rtol=1e-12)
    np.testing.assert_allclose(lagged["force"], reference["force"], rtol=1e-10)
    # ... and the ramp's end reaches the closed-form fraction of section 13.
    f = (lagged["rest_state"]["T_amorphous"][-1] - 25.0) / 35.0
    assert f == pytest.approx(ramp_fraction(3.5, 2.0, 35.0), rel=1e-9)


def test_the_structural_path_solves_its_ode():
    law = dict(t_m=2.0, t_ref=800.0, E_a=1.0e5, T_ref=100.0)
    t = np.linspace(0.0, 10.0, 20001)
    T = 25.0 + 3.5 * t
    path = structural_path(25.0, T, np.append(np.diff(t), 0.0), lag_time(T, **law))[:-1]

    def rhs(time, y):
        T_now = 25.0 + 3.5 * time
        return (T_now - y) / lag_time(T_now, **law)

    ode = solve_ivp(rhs, (0.0, 10.0), [25.0], t_eval=t[::1000], rtol=1e-10, atol=1e-10, method="LSODA")
    # The step's lag time at its start: first order in the step (dt = 5e-4 s).
    np.testing.assert_allclose(path[::1000], ode.y[0], rtol=0, atol=2e-3)
    assert path[-1] < T[-1] - 1.0  # it lags by more than a degree at the end


def test_only_the_amorphous_group_sees_the_structural_temperature():
    """At the ramp's end: the force of a static scene whose amorphous slope is scaled so that
    C_am(T) is the lagged value, bending at T: the lag reaches the amorphous group only."""
    sc = _ramp(**{"model.amorphous_lag": 3.0})
    res = run(sc)
    assert np.all(res["status"] == 0)
    T, T_am = res["temperature"][-1], res["rest_state"]["T_amorphous"][-1]
    m = sc.material
    assert T - T_am > 1.0
    static = sc.with_values(
        {
            "model.amorphous_lag": 0.0,
            "material.amorphous_rigidity_slope": m.amorphous_rigidity_slope * (T_am - m.T_ref) / (T - m.T_ref),
            "boundary.axial": "displacement",
        }
    )
    r = equilibrium(static, T, strain=0.05)
    assert r.converged
    np.testing.assert_allclose(res["force"][-1], r.force, rtol=1e-8)
    lag_all = equilibrium(
        sc.with_values({"model.amorphous_lag": 0.0, "boundary.axial": "displacement"}), T_am, strain=0.05
    )
    assert abs(lag_all.force - r.force) > 1e-3 * abs(r.force)  # lagging every group is another muscle


def test_the_amorphous_phase_stiffens_at_once_as_the_fibre_cools():
    """Heated, then cooled back to 25 C: the structural temperature lags on heating and follows
    the fibre down, so the muscle returns to its cold state; a lag both ways at the cold fibre's
    temperature would leave it frozen soft."""
    sc = _ramp(
        **{
            "model.amorphous_lag": 0.05,
            "actuation.profile": "step",
            "actuation.offset": 25.0,
            "actuation.amplitude": 35.0,
            "actuation.t_on": 1.0,
            "actuation.t_off": 6.0,
            "actuation.duration": 12.0,
            "actuation.steps": 601,
        }
    )
    res = run(sc)
    assert np.all(res["status"] == 0)
    T, T_am, t = res["temperature"], res["rest_state"]["T_amorphous"], res["time"]
    hot = (t > 1.0) & (t < 6.0)
    assert np.all(T_am[hot] < T[hot]) and T_am.max() > 45.0  # it lags while heated, and softens
    assert np.all(T_am <= T + 1e-12)
    assert T_am[-1] == pytest.approx(25.0, abs=1e-9)
    cold = run(sc.with_values({"model.amorphous_lag": 0.0}))
    np.testing.assert_allclose(res["force"][-1], cold["force"][-1], rtol=1e-9)
    both_ways = structural_path(25.0, T, np.append(np.diff(t), 0.0), lag_time(T, 0.05, 800.0, 1.0e5, 100.0))
    assert both_ways[-1] > 35.0  # frozen soft


def test_the_effects_step_is_its_path_one_step_at_a_time():
    from tcpa.effects.amorphous_lag import AmorphousLag

    sc = _ramp(**{"model.amorphous_lag": 1.0})
    e = AmorphousLag()
    T = np.array([25.0, 40.0, 60.0, 60.0, 50.0, 30.0])
    dt = np.ones(T.size)
    path = e.advance_path(25.0, T, T, dt, sc)
    steps = [25.0]
    for k in range(T.size):
        steps.append(e.advance(steps[-1], T[min(k + 1, T.size - 1)], T[k], dt[k], sc))
    np.testing.assert_array_equal(path, steps)
    assert path[-1] <= T[-1]  # it stiffened at once on the way down
