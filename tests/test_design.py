"""design: the inverse problem, a coil and its recipe from a stroke at a load."""

import math

import h5py
import numpy as np
import pytest
from conftest import CONFIGS
from tcpa_cli.main import app
from typer.testing import CliRunner

import tcpa
from tcpa.coils.coil import evaluate, pareto_mask, recipe
from tcpa.stages.design import design

RANGES = dict(spring_index=(1.5, 8.0, 14), pitch_ratio=(1.0, 2.0, 11), twist=(0.0, 300.0, 31))


@pytest.fixture(scope="module")
def dma():
    return tcpa.load_scene(CONFIGS / "dma.toml", {"temperatures.actuation": 62.0})


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_round_trip_a_random_geometry(dma, tmp_path, seed):
    """The stroke of a geometry picked at random in the ranges, given as the target, is met
    (within 1 %) by a design with the same or more work per fibre length."""
    rng = np.random.default_rng(seed)
    load = 0.5
    sc = dma.with_values({"boundary.axial": "force"})
    while True:  # a geometry in the ranges that is itself a stable, contracting design
        si, pd, tw = rng.uniform(2.0, 7.5), rng.uniform(1.05, 1.95), rng.uniform(60.0, 250.0)
        e = evaluate(sc, load, si, pd, tw)
        if bool(e["feasible"]) and float(e["stroke"]) > 0.01:
            break
    target, w0 = float(e["stroke"]), float(e["work_per_length"])
    r = design(dma, stroke=target, load=load, max_temperature=62.0, **RANGES).saved(tmp_path / "d.h5")
    assert r.status == "ok"
    p = r.summary.prediction
    assert abs(p["stroke"] - target) <= 0.01 * target
    assert p["work_per_length"] >= w0 * (1 - 1e-9)
    # The absolute work at the same muscle length: F * stroke * L, the same or more.
    L = r.summary.muscle_length_m
    assert p["work_J"] >= load * target * L * (1 - 0.01)


def test_infeasible_target_says_so_and_names_the_closest(dma, tmp_path):
    # 10 % at 20 N: every coil of the DMA table's fibre straightens under that load.
    r = design(dma, stroke=0.1, load=20.0, max_temperature=62.0, **RANGES).saved(tmp_path / "d.h5")
    assert r.status == "infeasible"
    msg = r.summary.message
    assert msg.startswith("no design in the ranges reaches a stroke of 0.1 at 20 N") and "the closest is" in msg
    with h5py.File(r.path) as f:  # never an empty file
        assert f.attrs["status_text"] == msg and f.attrs["closest_stroke"] < 0.1


def test_recipe_closed_forms(dma):
    rc = recipe(dma, 4.0, 1.5, 100.0, 0.05)
    d = dma.material.fiber_diameter
    a = 4.0 * d / 2
    b = 1.5 * d / (2 * math.pi)
    l0 = math.hypot(a, b)
    assert rc["mandrel_diameter_m"] == pytest.approx(3.0 * d)
    assert rc["coils_per_length_per_m"] == pytest.approx(1 / (1.5 * d))
    assert rc["fiber_length_m"] == pytest.approx(0.05 * l0 / b)  # L / sin(alpha_0)
    assert rc["insert_twist_turns"] == pytest.approx(rc["fiber_length_m"] * (100.0 + 1 / l0) / (2 * math.pi))
    # Coils in the muscle: its length over the pitch.
    assert rc["coils"] == pytest.approx(0.05 / (1.5 * d))


def test_pareto_mask():
    F = np.array([[1, 1], [2, 0], [0, 2], [0.5, 0.5], [np.nan, 3]])
    assert list(pareto_mask(F)) == [True, True, True, False, False]


def test_design_command_with_check(tmp_path):
    out = tmp_path / "d.h5"
    r = CliRunner().invoke(
        app,
        [
            "design",
            str(CONFIGS / "dma.toml"),
            "--stroke",
            "0.08",
            "--load",
            "0.5",
            "--max-temperature",
            "62",
            "--si",
            "2:6:9",
            "--pd",
            "1:2:6",
            "--check",
            "-o",
            str(out),
        ],
    )
    assert r.exit_code == 0, r.output
    assert "mandrel" in r.output and "simulated" in r.output and out.exists()
    with h5py.File(out) as f:
        assert f.attrs["kind"] == "design" and f["pareto"][()].any()


def test_design_figures(dma, tmp_path):
    from tcpa.plot import plot_result

    r = design(
        dma,
        stroke=0.08,
        load=0.5,
        max_temperature=62.0,
        spring_index=(2.0, 6.0, 6),
        pitch_ratio=(1.0, 2.0, 5),
        twist=(0.0, 300.0, 16),
        refine=False,
    ).saved(tmp_path / "d.h5")
    figs = plot_result(r.path)
    assert len(figs) == 2 and all(p.exists() for p in figs)
