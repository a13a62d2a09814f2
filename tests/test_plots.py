"""Figures: files written, expected axes and series present, no figure left open."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
from conftest import CONFIGS  # noqa: E402

import tcpa  # noqa: E402
from tcpa.paper.figures import figure_existence, figure_isotropic  # noqa: E402
from tcpa.plot import plot_result, style  # noqa: E402
from tcpa.testing import synthetic
from tcpa.testing.synthetic import SYNTHETIC_DMA_B2  # noqa: E402


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("plots")
    tor = tcpa.load_scene(CONFIGS / "torsion.toml")
    dma = tcpa.load_scene(CONFIGS / "dma.toml")
    t_csv = synthetic.torsion_csv(tor, tmp / "synthetic-torsion.csv", seed=0)
    d_csv = synthetic.tensile_csv(dma.with_values(SYNTHETIC_DMA_B2), tmp / "synthetic-dma.csv", seed=1)
    return {
        "fit-fiber": tcpa.fit_fiber(tor, t_csv).save(tmp / "ff.h5"),
        "fit-coupling": tcpa.fit_coupling(dma, d_csv, case="all", method="fast").save(tmp / "fc.h5"),
        "simulate-dma": tcpa.simulate_dma(dma).save(tmp / "dma.h5"),
        "simulate-isobaric": tcpa.simulate_isobaric(tcpa.load_scene(CONFIGS / "water.toml")).save(tmp / "iso.h5"),
        "sweep": tcpa.sweep(
            dma, None, spring_index=(1.5, 8, 6), pitch_ratio=(1, 2, 4), twist=(0, 200, 5), loads=15
        ).save(tmp / "sw.h5"),
    }


EXPECTED = {"fit-fiber": 3, "fit-coupling": 2, "simulate-dma": 1, "simulate-isobaric": 2, "sweep": 4}


@pytest.mark.parametrize("kind", list(EXPECTED))
def test_every_stage_draws_its_figures(results, kind, monkeypatch):
    seen = []
    real_save = style.save

    def spy(fig, path):
        seen.append([(ax.get_xlabel(), ax.get_ylabel(), [ln.get_label() for ln in ax.get_lines()]) for ax in fig.axes])
        return real_save(fig, path)

    monkeypatch.setattr(style, "save", spy)
    paths = plot_result(results[kind])
    assert len(paths) == EXPECTED[kind]
    for p in paths:
        assert p.exists() and p.stat().st_size > 5000 and p.suffix == ".png"
    assert plt.get_fignums() == []  # no figure left open
    for axes in seen:
        for xl, yl, _ in axes:
            for label in (xl, yl):
                if label:
                    assert "[" in label and "]" in label, label  # a quantity and its unit
    labels = [lab for axes in seen for _, _, labs in axes for lab in labs]
    if kind in ("fit-fiber", "fit-coupling"):
        assert any("SYNTHETIC" in lab for lab in labels)  # synthetic data says so
        assert any("model" in lab for lab in labels)


def test_unstable_points_are_drawn_differently(tmp_path, monkeypatch):
    # A free end with coupling: every equilibrium is a saddle within uniform helices.
    water = tcpa.load_scene(CONFIGS / "water.toml")
    r = tcpa.simulate_dma(water).saved(tmp_path / "w.h5")
    labels = []
    real_save = style.save
    monkeypatch.setattr(
        style,
        "save",
        lambda fig, p: labels.extend(ln.get_label() for ax in fig.axes for ln in ax.get_lines()) or real_save(fig, p),
    )
    plot_result(r.path)
    assert "unstable equilibrium" in labels


def test_isotropic_and_existence_figures(tmp_path):
    dma = tcpa.load_scene(CONFIGS / "dma.toml")
    paths = figure_isotropic(dma, tmp_path) + [figure_existence(dma, tmp_path, n=21)]
    assert all(p.exists() for p in paths) and plt.get_fignums() == []
