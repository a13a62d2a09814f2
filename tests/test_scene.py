"""Scenes: loading, overrides, refusal of bad input with the field, value and reason named."""

import math

import pytest
from conftest import CONFIGS

import tcpa
from tcpa.scene import parse_override


@pytest.mark.parametrize("name", ["dma", "water", "torsion"])
def test_shipped_configs_load(name):
    sc = tcpa.load_scene(CONFIGS / f"{name}.toml")
    assert sc.material.source
    assert sc.material.T_ref == 25.0


def test_paper_tables_as_printed():
    dma = tcpa.load_scene(CONFIGS / "dma.toml")
    assert (dma.geometry.helix_angle, dma.geometry.fiber_length_per_coil) == (0.27, 1.4e-3)
    assert dma.material.bending_rigidity == 2.42e-4 and dma.material.torsional_rigidity == 5.5e-5
    assert dma.material.bending_rigidity_slope == -3.1e-7
    water = tcpa.load_scene(CONFIGS / "water.toml")
    assert (water.geometry.helix_angle, water.geometry.fiber_length_per_coil) == (0.22, 1.2e-3)
    assert water.material.cubic_torsional_rigidity == 0.0 and water.model.torsion == "B"
    tor = tcpa.load_scene(CONFIGS / "torsion.toml")
    assert tor.material.cubic_torsional_rigidity == 1.65e-7 and tor.material.cubic_rigidity_slope == -2.1e-9


def test_unknown_field_suggests_closest_name():
    with pytest.raises(tcpa.SceneError, match="bending_rigidity"):
        tcpa.load_scene(CONFIGS / "dma.toml", {"material.bending_rigidty": 1e-4})


def test_unknown_option_value_is_refused():
    with pytest.raises(tcpa.SceneError, match="model.torsion"):
        tcpa.load_scene(CONFIGS / "dma.toml", {"model.torsion": "D"})


def test_overrides_apply_and_do_not_mutate_others():
    sc = tcpa.load_scene(CONFIGS / "dma.toml", {"model.torsion": "A", "coupling.B_C1": -1e-5})
    assert sc.model.torsion == "A" and sc.coupling.B_C1 == -1e-5
    assert sc.model.coupling == 1  # untouched


def test_parse_override_reads_toml_values():
    assert parse_override("coupling.B_C1=-1e-5") == ("coupling.B_C1", -1e-5)
    assert parse_override("model.torsion=A") == ("model.torsion", "A")
    assert parse_override("model.softening=['bending']") == ("model.softening", ["bending"])


def test_parse_override_unsets_an_optional_value():
    assert parse_override("actuation.t_off=none") == ("actuation.t_off", None)
    assert parse_override("actuation.t_off = NULL") == ("actuation.t_off", None)
    sc = tcpa.load_scene(CONFIGS / "coated-thread.toml", dict([parse_override("actuation.t_off=none")]))
    assert sc.actuation.t_off is None


def test_geometry_forms_agree():
    # The same helix given three ways gives the same (alpha_0, l_0).
    sc = tcpa.load_scene(CONFIGS / "dma.toml")
    a0, l0 = sc.rest_helix()
    d = sc.material.fiber_diameter
    a, b = l0 * math.cos(a0), l0 * math.sin(a0)
    g1 = {"geometry.helix_angle": None, "geometry.fiber_length_per_coil": None}
    s2 = sc.with_values({**g1, "geometry.spring_index": 2 * a / d, "geometry.pitch_ratio": 2 * math.pi * b / d})
    s3 = sc.with_values({**g1, "geometry.coil_radius": a, "geometry.coils_per_length": 1 / (2 * math.pi * b)})
    for s in (s2, s3):
        a_, l_ = s.rest_helix()
        assert a_ == pytest.approx(a0, rel=1e-14) and l_ == pytest.approx(l0, rel=1e-14)


def test_geometry_needs_exactly_one_form():
    with pytest.raises(tcpa.SceneError, match="exactly one"):
        tcpa.load_scene(CONFIGS / "dma.toml", {"geometry.spring_index": 2.0, "geometry.pitch_ratio": 1.0})
    with pytest.raises(tcpa.SceneError, match="incomplete"):
        tcpa.load_scene(CONFIGS / "dma.toml", {"geometry.fiber_length_per_coil": None})


def test_rigidity_non_positive_in_range_is_refused():
    # C_am(T) = 0.7 * 5.5e-5 - 7e-7 (T - 25) reaches zero at 80 C.
    with pytest.raises(tcpa.SceneError, match=r"amorphous rigidity.*at 90 C"):
        tcpa.load_scene(CONFIGS / "dma.toml", {"temperatures.actuation": 90.0})
    # Without amorphous softening the same temperature is fine.
    tcpa.load_scene(CONFIGS / "dma.toml", {"temperatures.actuation": 90.0, "model.softening": ["bending"]})


@pytest.mark.parametrize(
    "field,value",
    [
        ("material.bending_rigidity", -1e-4),
        ("material.fiber_diameter", 0.0),
        ("material.torsional_rigidity", float("nan")),
        ("coupling.B_C1", float("inf")),
        ("geometry.helix_angle", 2.0),
    ],
)
def test_bad_values_are_refused_with_the_field_named(field, value):
    with pytest.raises(tcpa.SceneError, match=field.split(".")[1]):
        tcpa.load_scene(CONFIGS / "dma.toml", {field: value})


def test_nan_in_toml_file_is_refused(tmp_path):
    text = (CONFIGS / "dma.toml").read_text().replace("bending_rigidity = 2.42e-4", "bending_rigidity = nan")
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(tcpa.SceneError, match="bending_rigidity"):
        tcpa.load_scene(p)


def test_resolved_scene_round_trips(tmp_path):
    sc = tcpa.load_scene(CONFIGS / "dma.toml", {"coupling.B_C1": 3e-6})
    p = tmp_path / "resolved.toml"
    p.write_text(sc.to_toml())
    again = tcpa.load_scene(p)
    assert again == sc and again.sha256() == sc.sha256()
