"""The glass-transition temperature law (the specification, section 14) against its closed form and the
facts the specification lists."""

import math

import numpy as np
import pytest
from conftest import CONFIGS

import tcpa
from tcpa.physics.model import build_model

T_G, W, R_AM, R_B = 70.0, 6.0, 0.25, 0.4


def _scene(**extra):
    over = {
        "model.softening_law": "glass_transition",
        "material.glass_transition_temperature": T_G,
        "material.glass_transition_width": W,
        "material.amorphous_rubbery_fraction": R_AM,
        "material.bending_rubbery_fraction": R_B,
        "temperatures.actuation": 150.0,
        **extra,
    }
    return tcpa.load_scene(CONFIGS / "dma.toml", over)


def _glassy(X_ref, r, T_ref=25.0):
    # X(T_ref) = X_g (r + (1 - r) / (1 + exp((T_ref - T_g)/w))), solved for X_g.
    return X_ref / (r + (1 - r) / (1 + math.exp((T_ref - T_G) / W)))


def test_the_law_is_only_evaluated_when_the_scene_names_it():
    assert "glass_transition_softening" in [e.name for e in build_model(_scene()).effects]
    lin = build_model(tcpa.load_scene(CONFIGS / "dma.toml"))
    assert "glass_transition_softening" not in [e.name for e in lin.effects] and "temperature_softening" in [
        e.name for e in lin.effects
    ]


def test_closed_form_facts():
    sc = _scene()
    m = build_model(sc)
    B_ref, C_am_ref = sc.material.bending_rigidity, sc.material.torsional_rigidity * (1 - sc.material.crystallinity)
    for name, X_ref, r in (("B", B_ref, R_B), ("C_am", C_am_ref, R_AM)):
        X_g = _glassy(X_ref, r)
        X_r = r * X_g
        at = lambda T, name=name: float(m.rigidities(np.array(T))[name])  # noqa: E731
        assert at(sc.material.T_ref) == pytest.approx(X_ref, rel=1e-14)  # nothing changes at T_ref
        assert at(T_G) == pytest.approx((X_g + X_r) / 2, rel=1e-14)
        assert at(T_G - 60 * W) == pytest.approx(X_g, rel=1e-14) and at(T_G + 60 * W) == pytest.approx(X_r, rel=1e-14)
        h = 1e-3
        slope = (at(T_G + h) - at(T_G - h)) / (2 * h)
        assert slope == pytest.approx(-(X_g - X_r) / (4 * W), rel=1e-6)
    # The crystalline phase is in no softening group: it keeps its value.
    C = m.rigidities(np.array([25.0, T_G, 140.0]))["C"]
    np.testing.assert_array_equal(C, sc.material.torsional_rigidity * sc.material.crystallinity)


def test_a_wide_transition_is_the_linear_law_of_its_slope_near_T_g():
    w = 2000.0
    sc = _scene(**{"material.glass_transition_width": w})
    m = build_model(sc)
    X_g = sc.material.bending_rigidity / (R_B + (1 - R_B) / (1 + math.exp((25.0 - T_G) / w)))
    slope = -(X_g - R_B * X_g) / (4 * w)
    dT = np.array([-20.0, -5.0, 5.0, 20.0])
    B = m.rigidities(T_G + dT)["B"]
    B_mid = float(m.rigidities(np.array(T_G))["B"])
    # s(T) - 1/2 = -x/4 + x^3/48 - ...: the cubic term is (dT/w)^3/48 of X_g - X_r.
    np.testing.assert_allclose(B, B_mid + slope * dT, rtol=0, atol=(X_g * (1 - R_B)) * (20 / w) ** 3 / 40)


def test_rigidities_stay_positive_far_above_the_transition():
    # Under the linear law of the DMA table the amorphous rigidity is gone near 80 C, and a scene
    # heated to 150 C is refused; under this law the rubbery plateau keeps it positive.
    with pytest.raises(tcpa.SceneError, match="not positive"):
        tcpa.load_scene(CONFIGS / "dma.toml", {"temperatures.actuation": 150.0})
    r = tcpa.equilibrium(_scene(), np.array([25.0, 70.0, 150.0]), force=0.5)
    assert r.converged.all()
    # With the amorphous phase alone softening, the stored twist is released: it contracts.
    am = _scene(**{"model.softening": ["amorphous"]})
    r = tcpa.equilibrium(am, np.array([25.0, 70.0, 150.0]), force=0.5)
    assert r.converged.all() and np.all(np.diff(r.strain) < 0)
