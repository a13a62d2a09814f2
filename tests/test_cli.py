"""The command line: stages run, write results, refuse bad input in one clear line."""

import h5py
import pytest
from conftest import CONFIGS
from tcpa_cli.main import app
from typer.testing import CliRunner

import tcpa
from tcpa.testing import synthetic

runner = CliRunner()


def test_help_lists_the_stages():
    r = runner.invoke(app, ["--help"])
    assert r.exit_code == 0
    for stage in ("fit-fiber", "fit-coupling", "simulate-dma", "simulate-isobaric", "sweep", "show", "reproduce"):
        assert stage in r.output


def test_fit_fiber_then_show(tmp_path):
    data = synthetic.torsion_csv(tcpa.load_scene(CONFIGS / "torsion.toml"), tmp_path / "t.csv", seed=0)
    out = tmp_path / "ff.h5"
    r = runner.invoke(app, ["fit-fiber", str(CONFIGS / "torsion.toml"), "--data", str(data), "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert out.exists() and out.with_suffix(".toml").exists()
    with h5py.File(out) as f:
        assert f.attrs["kind"] == "fit-fiber" and "fit-fiber" in f.attrs["command"]
    r = runner.invoke(app, ["show", str(out)])
    assert r.exit_code == 0 and "git_commit" in r.output and "params/" in r.output
    # The same command again refuses to overwrite, and says how.
    r = runner.invoke(app, ["fit-fiber", str(CONFIGS / "torsion.toml"), "--data", str(data), "-o", str(out)])
    assert r.exit_code == 2 and "--overwrite" in r.output


def test_simulate_dma_with_set_override(tmp_path):
    out = tmp_path / "dma.h5"
    r = runner.invoke(app, ["simulate-dma", str(CONFIGS / "dma.toml"), "--set", "model.torsion=A", "-o", str(out)])
    assert r.exit_code == 0, r.output
    with h5py.File(out) as f:
        assert 'torsion = "A"' in f.attrs["scene_toml"]
        # Case A elongates when heated: no free stroke.
        assert f["free_stroke_strain"][()] < 0 if "free_stroke_strain" in f else f.attrs["free_stroke_strain"] < 0


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--set", "material.bending_rigidty=1e-4"], "bending_rigidity"),
        (["--set", "temperatures.actuation=95"], "amorphous rigidity"),
        (["--set", "model.coupling=3"], "model.coupling"),
    ],
)
def test_bad_input_is_one_clear_line(tmp_path, args, needle):
    r = runner.invoke(app, ["simulate-dma", str(CONFIGS / "dma.toml"), *args, "-o", str(tmp_path / "x.h5")])
    assert r.exit_code == 2
    assert needle in r.output and "Traceback" not in r.output
    assert not (tmp_path / "x.h5").exists()


def test_bad_data_names_file_line_and_column(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("temperature_C,strain,force_N\n25,0.1,1\n62,x,1\n")
    r = runner.invoke(
        app, ["fit-coupling", str(CONFIGS / "dma.toml"), "--data", str(bad), "-o", str(tmp_path / "f.h5")]
    )
    assert r.exit_code == 2 and f"{bad}:3: column 'strain'" in r.output.replace("\n", "")


def test_bundled_scenes_by_name_and_a_new_working_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no project folder here: the scenes come from the package
    r = runner.invoke(app, ["scenes"])
    names = [ln.split()[0] for ln in r.output.splitlines()]
    assert r.exit_code == 0 and {"dma", "coated-thread", "joule"} <= set(names)
    r = runner.invoke(app, ["simulate-dma", "dma", "-o", "x.h5"])
    assert r.exit_code == 0, r.output
    assert r.output.startswith("simulate-dma: ok")
    r = runner.invoke(app, ["init", "work"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "work/configs/dma.toml").read_text() == (CONFIGS / "dma.toml").read_text()
    assert (tmp_path / "work/experiments/data/monocoil-0p74mm-isometric.csv").exists()
    r = runner.invoke(app, ["init", "work"])
    assert r.exit_code == 2 and "exists" in r.output
    r = runner.invoke(app, ["simulate-dma", "no_such_scene"])
    assert r.exit_code == 2 and "bundled: coated-thread, dma," in r.output


def test_tables_fit_80_columns_and_json_is_one_object(tmp_path, monkeypatch):
    import json

    monkeypatch.setenv("COLUMNS", "80")
    data = synthetic.tensile_csv(tcpa.load_scene(CONFIGS / "dma.toml"), tmp_path / "d.csv", seed=0)
    r = runner.invoke(app, ["fit-coupling", "dma", "--data", str(data), "--case", "B1", "-o", str(tmp_path / "f.h5")])
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    assert lines[0].startswith("fit-coupling: ok") and max(len(ln) for ln in lines[1:]) <= 80
    assert "…" not in r.output and any(ln.startswith("coupling.B_C1 ") for ln in lines)  # one parameter per row
    r = runner.invoke(app, ["--json", "simulate-dma", "dma", "-o", str(tmp_path / "d.h5")])
    assert r.exit_code == 0, r.output
    got = json.loads(r.output)
    assert got["first_line"].startswith("simulate-dma: ok") and got["kind"] == "map" and got["failed"] == 0


def test_ranges_say_their_spacing(tmp_path):
    from tcpa_cli.inputs import parse_range

    np = pytest.importorskip("numpy")
    np.testing.assert_allclose(parse_range("1:100:3:log"), [1, 10, 100])
    np.testing.assert_allclose(parse_range("0:1:3"), [0, 0.5, 1])
    with pytest.raises(ValueError, match="lo:hi:n:log"):
        parse_range("1:2:3:cubic")


def test_doctor_says_what_is_installed():
    r = runner.invoke(app, ["doctor"])
    assert r.exit_code == 0, r.output
    assert "kernel cache:" in r.output and "extra dask:" in r.output and "effects: bending" in r.output


def test_doctor_warm_says_which_path_a_fit_takes():
    r = runner.invoke(app, ["doctor", "--warm"])
    assert r.exit_code == 0, r.output
    assert "fit evaluation: compiled (the DMA scene's case B2 fit" in r.output


def test_a_table_of_rows_with_different_keys_shows_every_column(capsys):
    from tcpa_cli.render import print_table

    print_table(
        "t", [{"executor": "in-process", "sweep_s": 0.1}, {"executor": "paper fit", "fit_s": 0.3, "trials": 30}]
    )
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].split(" | ") == ["executor  ", "sweep_s", "fit_s", "trials"]
    assert lines[3].split(" | ")[0].strip() == "in-process" and lines[4].rstrip().endswith("| 0.3   | 30")
