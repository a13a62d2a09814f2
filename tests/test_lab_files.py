"""Lab files as they come: every shipped example and real dataset, rewritten as lab files write
it (units in the names, a unit row, a spreadsheet, no header, ``;`` and a decimal comma, a wide
sheet, a separate temperature log, three replicates), reads back to the tidy table it came from
to 1e-12 relative and gives the same fit; each malformed form is refused in one line that names
the file and the column.

The reference for every comparison is the tidy file itself (read by the same reader with no
mapping): the forms are written from it by :mod:`tcpa.testing.labforms` with the conversion
factors of the lab units (1 gf = 9.80665e-3 N exactly, 1 deg = pi/180 rad, ...), independently of
pint, which the reader uses.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import CONFIGS
from tcpa_cli.main import app
from typer.testing import CliRunner

import tcpa
from tcpa.errors import DataError
from tcpa.io.tables import ReadSpec, read_table, read_tables, tidy_csv
from tcpa.io.units import convert, split_name
from tcpa.testing.labforms import FORMS, replicate_spread, write_form, write_wide
from tcpa.thermal.records import read_record, read_records

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "experiments").glob("*.csv")) + sorted((ROOT / "experiments" / "data").glob("*.csv"))
STD = {
    "force_N": "force_std_N",
    "force_change_N": "force_change_std_N",
    "strain": "strain_std",
    "displacement_m": "displacement_std_m",
    "temperature_C": "temperature_std_C",
}
runner = CliRunner()


def assert_same_table(got: dict, want: dict) -> None:
    assert set(got) == set(want), (sorted(got), sorted(want))
    for k, a in want.items():
        b = got[k]
        if a.dtype.kind == "U":
            assert np.array_equal(a, b), k
        else:
            np.testing.assert_allclose(b, a, rtol=1e-12, atol=0, err_msg=k)


def expected(columns: dict, form: str) -> dict:
    """The tidy table a form reads back to: the table itself, and for replicates the spread
    :func:`replicate_spread` gave them in each measured column's ``_std`` column."""
    if form != "replicates":
        return dict(columns)
    out = {k: v for k, v in columns.items() if "_std" not in k}
    for k, s in replicate_spread(columns).items():
        if k in STD:  # a quantity with no standard-deviation column (a torque) is averaged only
            out[STD[k]] = s
    return out


def applicable(columns: dict, form: str) -> bool:
    return form != "split_log" or ("time_s" in columns and "temperature_C" in columns)


CASES = [(p, f) for p in EXAMPLES for f in FORMS if applicable(read_table(p).columns, f)]


def test_every_example_is_covered():
    names = {p.name for p in EXAMPLES}
    assert {"synthetic-torsion.csv", "synthetic-dma-B2.csv", "synthetic-thermal-step.csv"} <= names
    assert len([p for p in EXAMPLES if "synthetic" not in p.name]) == 3  # the real isometric datasets
    assert {f for _, f in CASES} == set(FORMS)


@pytest.mark.parametrize(("path", "form"), CASES, ids=[f"{p.stem}-{f}" for p, f in CASES])
def test_each_form_reads_back_to_the_tidy_table(path, form, tmp_path):
    tidy = read_table(path).columns
    files, spec = write_form(tidy, form, tmp_path, path.stem)
    got = read_table(files[0], spec)
    assert_same_table(got.columns, expected(tidy, form))
    # The reading says what it did, beside each file's sha256.
    assert len(got.reading["sha256"]) == 64
    converted = [c for c in got.reading["columns"] if c["factor"] != 1.0 or c["offset"] != 0.0]
    if form in ("grams", "mN", "unit_row", "xlsx", "semicolon", "kelvin"):
        assert converted, "a lab-unit form converts at least one column"


def test_displacement_in_mm_reads_back_in_metres(tmp_path):
    """The encoder's export: ``Linear displacement (mm)``, ``Input Signal`` (on/off)."""
    step = read_table(ROOT / "experiments" / "synthetic-thermal-step.csv").columns
    t = step["time_s"]
    u = (step["current_A"] > 0).astype(float)
    x_m = step["strain"] * 0.1
    (tmp_path / "enc.csv").write_text(
        '"Time (s)","Linear displacement (mm)","Input Signal"\n'
        + "".join(f"{float(a)!r},{float(b) * 1e3!r},{float(c):g}\n" for a, b, c in zip(t, x_m, u, strict=True))
    )
    got = read_table(tmp_path / "enc.csv", ReadSpec(columns={"Input Signal": "input"}))
    assert_same_table(got.columns, {"time_s": t, "displacement_m": x_m, "input": u})
    assert {c["column"]: c["source"] for c in got.reading["columns"]}["Input Signal"] == "mapping"


def test_rheometer_sheet_with_a_unit_row(tmp_path):
    """A rheometer's sheet: names over a unit row (s, rad, µm, µN.m, N); the gap is ignored by mapping."""
    pd = pytest.importorskip("pandas")
    rng = np.random.default_rng(0)
    t, phi, gap, torque, axial = (rng.uniform(0.1, 2.0, 7) for _ in range(5))
    frame = pd.DataFrame(
        [["s", "rad", "µm", "µN.m", "N"]] + [list(r) for r in zip(t, phi, gap, torque, axial, strict=True)],
        columns=["Time", "Displacement", "Gap", "Torque", "Axial force"],
    )
    frame.to_excel(tmp_path / "rheo.xlsx", sheet_name="Run 1", index=False)
    spec = ReadSpec(columns={"Displacement": "rotation", "Gap": "ignore", "Axial force": "force"}, sheet="Run 1")
    got = read_table(tmp_path / "rheo.xlsx", spec)
    assert_same_table(got.columns, {"time_s": t, "rotation_rad": phi, "torque_Nm": torque * 1e-6, "force_N": axial})


def test_wide_summary_sheet_is_one_record_per_power(tmp_path):
    """``t (sec), 1W (mN), st dev, ...``: each pair a run at the power its name carries."""
    paths = sorted((ROOT / "experiments").glob("synthetic-joule-isometric-*W.csv"))
    runs = []
    for p in paths:
        cols = read_table(p).columns
        runs.append((float(cols["power_W"].max()), cols))
    wide = write_wide(runs, tmp_path / "summary.csv")
    scene = tcpa.load_scene(CONFIGS / "joule.toml", {"data.wide": "{P}W (mN)", "data.input_window": [5.0, 65.0]})
    got = read_records(wide, scene)
    assert [r.level for r in got] == pytest.approx([P for P, _ in runs], rel=1e-12)
    for rec, p in zip(got, paths, strict=True):
        ref = read_record(p, tcpa.load_scene(CONFIGS / "joule.toml"))
        np.testing.assert_allclose(rec.time, ref.time, rtol=1e-12, atol=0)
        np.testing.assert_allclose(rec.input, ref.input, rtol=1e-12, atol=0)
        for k, v in ref.values.items():
            np.testing.assert_allclose(rec.values[k], v, rtol=1e-12, atol=0, err_msg=k)
            np.testing.assert_allclose(rec.std[k], ref.std[k], rtol=1e-12, atol=0, err_msg=k)
        assert rec.condition == {"P": pytest.approx(float(ref.input.max()))}


def test_camera_log_merged_says_how_far_apart_the_time_bases_are(tmp_path):
    tidy = read_table(ROOT / "experiments" / "synthetic-thermal-step.csv").columns
    files, spec = write_form(tidy, "split_log", tmp_path, "step")
    got = read_table(files[0], spec)
    merged = got.reading["merged"]
    assert merged["on"] == "time_s" and merged["unit"] == "s" and merged["columns"] == ["temperature_C"]
    # The camera's samples: every record time and the midpoints (written so), 1 s beyond each end.
    t = tidy["time_s"]
    assert merged["nearest_sample"]["max"] == 0.0
    assert merged["overlap"] == pytest.approx([t[0], t[-1]])
    assert merged["start_offset"] == pytest.approx(-1.0)
    assert merged["sample_spacing"]["other"] == pytest.approx(0.5 * float(np.median(np.diff(t))))
    # A log sampled only between the record's rows: every row is half a step from a sample.
    mid = 0.5 * (t[1:] + t[:-1])
    lt = np.concatenate([[t[0] - 1.0], mid, [t[-1] + 1.0]])
    log = tmp_path / "between.csv"
    log.write_text("Time (s),Temperature (°C)\n" + "".join(f"{float(a)!r},30.0\n" for a in lt))
    got = read_table(files[0], ReadSpec(merge=str(log)))
    inner = np.abs(t[1:-1] - mid[:-1])
    assert got.reading["merged"]["nearest_sample"]["max"] == pytest.approx(
        max(inner.max(), 1.0 if t.size < 2 else np.abs(t[0] - mid[0]))
    )
    np.testing.assert_array_equal(got.columns["temperature_C"], np.full(t.size, 30.0))


# ---- the same fit -------------------------------------------------------------------------------


def _fit_fiber(path, spec_over=None):
    from tcpa.stages.fit_fiber import fit_fiber

    return fit_fiber(tcpa.load_scene(CONFIGS / "torsion.toml", spec_over or {}), path)


def _overrides(spec: ReadSpec) -> dict:
    out: dict = {}
    if spec.sheet is not None:
        out["data.sheet"] = spec.sheet
    if spec.names is not None:
        out["data.names"] = list(spec.names)
    if spec.replicates:
        out["data.replicates"] = list(spec.replicates)
    if spec.merge:
        out["data.merge"] = spec.merge
    return out


@pytest.mark.parametrize("form", [f for f in FORMS if f not in ("split_log", "replicates")])
def test_fit_fiber_is_the_same_from_every_form(form, tmp_path):
    src = ROOT / "experiments" / "synthetic-torsion.csv"
    ref = _fit_fiber(src)
    files, spec = write_form(read_table(src).columns, form, tmp_path, "torsion")
    res = _fit_fiber(files[0], _overrides(spec))
    # The data agree to 1e-12; the fit stops at its optimizer's tolerance, so the parameters
    # agree to a millionth of their own uncertainty.
    for k, v in ref.params.items():
        assert abs(res.params[k] - v) <= 1e-6 * ref.summary.uncertainty[k], k
    # The provenance says how the data were read.
    reading = res.provenance["readings"]["torsion"]
    assert len(reading["sha256"]) == 64 and reading["columns"]


def test_fit_coupling_is_the_same_from_a_spreadsheet(tmp_path):
    from tcpa.stages.fit_coupling import fit_coupling

    src = ROOT / "experiments" / "synthetic-dma-B2.csv"
    files, spec = write_form(read_table(src).columns, "xlsx", tmp_path, "dma")
    ref = fit_coupling(tcpa.load_scene(CONFIGS / "dma.toml"), src, case="B2")
    res = fit_coupling(tcpa.load_scene(CONFIGS / "dma.toml", _overrides(spec)), files[0], case="B2")
    # The data agree to 1e-15 (grams-force and back); the search stops at its own tolerance.
    for k, v in ref.params.items():
        assert res.params[k] == (pytest.approx(v, rel=1e-5) if isinstance(v, float) else v), k
    assert res.rmse == pytest.approx(ref.rmse, rel=1e-6)


def test_fit_thermal_is_the_same_with_a_separate_camera_log(tmp_path):
    from tcpa.stages.fit_thermal import fit_thermal

    src = ROOT / "experiments" / "synthetic-thermal-step.csv"
    files, spec = write_form(read_table(src).columns, "split_log", tmp_path, "step")
    over = {"temperatures.actuation": 78.0}
    ref = fit_thermal(tcpa.load_scene(CONFIGS / "dma.toml", over), src)
    res = fit_thermal(tcpa.load_scene(CONFIGS / "dma.toml", {**over, **_overrides(spec)}), files[0])
    for k, v in ref.params.items():
        assert res.params[k] == pytest.approx(v, rel=1e-8), k


def test_save_data_reads_back_to_the_same_fit_bit_for_bit(tmp_path):
    src = ROOT / "experiments" / "synthetic-torsion.csv"
    files, _ = write_form(read_table(src).columns, "xlsx", tmp_path, "torsion")
    args = ["fit-fiber", str(CONFIGS / "torsion.toml"), "--sheet", "data", "--save-data"]
    r = runner.invoke(app, [*args, "--data", str(files[0]), "-o", str(tmp_path / "a.h5")])
    assert r.exit_code == 0, r.output
    tidy = tmp_path / "a.data-0.csv"
    assert tidy.exists() and "tidy data" in r.output
    r = runner.invoke(
        app, ["fit-fiber", str(CONFIGS / "torsion.toml"), "--data", str(tidy), "-o", str(tmp_path / "b.h5")]
    )
    assert r.exit_code == 0, r.output
    with h5py.File(tmp_path / "a.h5") as a, h5py.File(tmp_path / "b.h5") as b:
        for k in a["params"].attrs:
            assert a["params"].attrs[k] == b["params"].attrs[k], k
        reading = json.loads(a.attrs["data_reading"])["torsion"]
        units = {c["column"]: c["unit"] for c in reading["columns"]}
        assert units["Torque (µN.m)"] == "µN.m" and units["Rotation (deg)"] == "deg"

    # Reading the tidy table back gives the tidy table again, character for character.
    def body(text):
        return [ln for ln in text.splitlines() if not ln.startswith("#")]

    assert body(tidy_csv(read_table(tidy))) == body(tidy.read_text())


# ---- units --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "role", "factor", "offset"),
    [
        ("Force (g)", "force", 9.80665e-3, 0.0),
        ("force [mN]", "force", 1e-3, 0.0),
        ("force_mN", "force", 1e-3, 0.0),
        ("Temperature (°C)", "temperature", 1.0, 0.0),
        ("Temperature (K)", "temperature", 1.0, -273.15),
        ("Temperature (°F)", "temperature", 5.0 / 9.0, -32.0 * 5.0 / 9.0),
        ("Time (sec)", "time", 1.0, 0.0),
        ("Time (min)", "time", 60.0, 0.0),
        ("Torque (µN.m)", "torque", 1e-6, 0.0),
        ("Torque (mN m)", "torque", 1e-3, 0.0),
        ("Rotation (deg)", "rotation", np.pi / 180.0, 0.0),
        ("Rotation (turns)", "rotation", 2.0 * np.pi, 0.0),
        ("Strain (%)", "strain", 1e-2, 0.0),
        ("Linear displacement (mm)", "displacement", 1e-3, 0.0),
        ("Current (mA)", "current", 1e-3, 0.0),
        ("Power (mW)", "power", 1e-3, 0.0),
    ],
)
def test_units_in_names(name, role, factor, offset):
    """Factors by hand (CODATA and the definitions of gf, deg, turn, °F), against pint's."""
    base, unit = split_name(name)
    c = convert(unit, role)
    assert c.factor == pytest.approx(factor, rel=1e-12)
    assert c.offset == pytest.approx(offset, rel=1e-12, abs=1e-12)


# ---- malformed forms: one line, naming the file and the column ---------------------------------


def _one_line(exc: DataError, *words: str) -> str:
    msg = str(exc.value)
    assert "\n" not in msg, msg
    for w in words:
        assert w in msg, (w, msg)
    return msg


def _csv(tmp_path, text: str, name="f.csv") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_unknown_unit(tmp_path):
    p = _csv(tmp_path, "Time (s),Force (blorps)\n0,1\n1,2\n")
    with pytest.raises(DataError) as e:
        read_table(p)
    _one_line(e, str(p), "Force (blorps)", "blorps")


def test_unit_of_the_wrong_dimension(tmp_path):
    p = _csv(tmp_path, "Time (s),Force (mm)\n0,1\n1,2\n")
    with pytest.raises(DataError) as e:
        read_table(p, ReadSpec(columns={"Force (mm)": "force"}))
    _one_line(e, str(p), "Force (mm)", "force")


def test_unit_row_of_the_wrong_dimension(tmp_path):
    p = _csv(tmp_path, "Time,Torque\ns,kg\n0,1\n1,2\n")
    with pytest.raises(DataError) as e:
        read_table(p)
    _one_line(e, str(p), "Torque", "kg")


def test_mapping_names_a_column_the_file_lacks(tmp_path):
    p = _csv(tmp_path, "Time (s),Force (g)\n0,1\n1,2\n")
    with pytest.raises(DataError) as e:
        read_table(p, ReadSpec(columns={"Input Signal": "input"}))
    _one_line(e, str(p), "Input Signal", "Force (g)")


def test_mapping_to_an_unknown_role(tmp_path):
    p = _csv(tmp_path, "Time (s),Force (g)\n0,1\n1,2\n")
    with pytest.raises(DataError) as e:
        read_table(p, ReadSpec(columns={"Force (g)": "forse"}))
    _one_line(e, str(p), "forse")


def test_two_columns_of_one_role(tmp_path):
    p = _csv(tmp_path, "Time (s),Force (g),Load (mN)\n0,1,2\n1,2,3\n")
    with pytest.raises(DataError) as e:
        read_table(p, ReadSpec(columns={"Load (mN)": "force"}))
    _one_line(e, str(p), "Force (g)", "Load (mN)", "force")


def test_wide_pattern_that_matches_nothing(tmp_path):
    p = _csv(tmp_path, "t (sec),1W (mN),st dev\n0,1,0.1\n1,2,0.1\n")
    with pytest.raises(DataError) as e:
        read_tables(p, ReadSpec(wide="{I}A (mN)"))
    _one_line(e, str(p), "{I}A (mN)")


def test_merge_without_overlap(tmp_path):
    p = _csv(tmp_path, "time_s,current_A,strain\n0,0,0\n1,1,0.01\n2,1,0.02\n")
    log = _csv(tmp_path, "Time (s),Temperature (°C)\n10,25\n11,26\n", "log.csv")
    with pytest.raises(DataError) as e:
        read_table(p, ReadSpec(merge=str(log)))
    _one_line(e, str(log), "overlap")


def test_names_count_mismatch(tmp_path):
    p = _csv(tmp_path, "0,1,2\n1,2,3\n")
    with pytest.raises(DataError) as e:
        read_table(p, ReadSpec(names=("time_s", "strain")))
    _one_line(e, str(p), "2", "3")


def test_a_header_where_names_say_there_is_none(tmp_path):
    p = _csv(tmp_path, "Time (s),Force (g)\n0,1\n1,2\n")
    with pytest.raises(DataError) as e:
        read_table(p, ReadSpec(names=("time_s", "force_N")))
    _one_line(e, str(p), "no header")


def test_no_header_and_no_names(tmp_path):
    p = _csv(tmp_path, "0,1,2\n1,2,3\n")
    with pytest.raises(DataError) as e:
        read_table(p)
    _one_line(e, str(p), "--columns")


def test_unknown_sheet(tmp_path):
    pd = pytest.importorskip("pandas")
    pd.DataFrame({"Time (s)": [0.0, 1.0], "Force (g)": [1.0, 2.0]}).to_excel(tmp_path / "a.xlsx", sheet_name="run")
    with pytest.raises(DataError) as e:
        read_table(tmp_path / "a.xlsx", ReadSpec(sheet="Run 2"))
    _one_line(e, str(tmp_path / "a.xlsx"), "Run 2", "run")


def test_a_cell_that_is_not_a_number(tmp_path):
    p = _csv(tmp_path, "Time (s),Force (g)\n0,1\n1,oops\n")
    with pytest.raises(DataError) as e:
        read_table(p)
    _one_line(e, f"{p}:3", "Force (g)", "oops")


def test_replicates_of_different_rows(tmp_path):
    a = _csv(tmp_path, "temperature_C,strain,force_N\n25,0,0\n25,0.1,1\n", "a.csv")
    b = _csv(tmp_path, "temperature_C,strain,force_N\n25,0,0\n", "b.csv")
    with pytest.raises(DataError) as e:
        read_table(a, ReadSpec(replicates=(str(b),)))
    _one_line(e, str(b), "same rows")
    c = _csv(tmp_path, "temperature_C,strain,force_N\n26,0.01,0.1\n26,0.2,2\n", "c.csv")
    with pytest.raises(DataError) as e:
        read_table(a, ReadSpec(replicates=(str(c),)))
    _one_line(e, str(c), "no column is the same")


def test_replicates_of_a_force_controlled_test_average_the_strain(tmp_path):
    """The set points (temperature, force) are equal in every replicate; the strain is measured."""
    rows = [(25.0, 0.0, 0.0), (25.0, 0.5, 0.01), (62.0, 0.5, 0.03)]
    for k, d in enumerate((-0.001, 0.0, 0.001)):
        _csv(
            tmp_path, "temperature_C,force_N,strain\n" + "".join(f"{T},{F},{e + d}\n" for T, F, e in rows), f"r{k}.csv"
        )
    got = read_table(tmp_path / "r0.csv", ReadSpec(replicates=(str(tmp_path / "r1.csv"), str(tmp_path / "r2.csv"))))
    np.testing.assert_allclose(got.columns["strain"], [e for _, _, e in rows], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(got.columns["strain_std"], 0.001, rtol=1e-9)
    assert (
        "force_std_N" not in got.columns and "set points temperature_C, force_N" in got.reading["replicates"]["aligned"]
    )


def test_cli_errors_are_one_line(tmp_path):
    p = _csv(tmp_path, "Time (s),Force (blorps)\n0,1\n1,2\n")
    r = runner.invoke(app, ["data", "inspect", str(p)])
    assert r.exit_code == 2
    assert r.output.strip().count("\n") == 0 and "blorps" in r.output
    r = runner.invoke(app, ["data", "inspect", str(p), "--column", "Force (blorps)"])
    assert r.exit_code == 2 and "--column" in r.output and r.output.strip().count("\n") == 0


# ---- tcpa data inspect --------------------------------------------------------------------------


def test_inspect_says_how_the_file_will_be_read(tmp_path, monkeypatch):
    src = ROOT / "experiments" / "synthetic-torsion.csv"
    files, _ = write_form(read_table(src).columns, "grams", tmp_path, "torsion")
    monkeypatch.chdir(tmp_path)  # a short path: only the file's own name may pass 80 columns
    r = runner.invoke(app, ["data", "inspect", files[0].name], env={"COLUMNS": "80"})
    assert r.exit_code == 0, r.output
    assert max(len(line) for line in r.output.splitlines()) <= 80
    assert "x 1e-06" in r.output and "fit-fiber" in r.output and "297 rows" in r.output
    r = runner.invoke(app, ["data", "inspect", str(files[0]), "--json"])
    d = json.loads(r.output)
    (table,) = d["tables"]
    torque = next(c for c in table["columns"] if c["tidy"] == "torque_Nm")
    assert torque["unit"] == "µN.m" and torque["factor"] == pytest.approx(1e-6)
    K = read_table(src).columns["torque_Nm"]
    assert table["ranges"]["torque_Nm"] == pytest.approx([K.min(), K.max()], rel=1e-12)
    assert table["rows"] == K.size
    feeds = {f["stage"]: f for f in table["feeds"]}
    assert feeds["fit-fiber"]["feeds"] and not feeds["fit-thermal"]["feeds"]
    assert "time_s" in " ".join(feeds["fit-thermal"]["missing"])


def test_tidy_refuses_to_overwrite(tmp_path):
    src = ROOT / "experiments" / "synthetic-torsion.csv"
    out = tmp_path / "t.csv"
    out.write_text("keep")
    r = runner.invoke(app, ["data", "tidy", str(src), "-o", str(out)])
    assert r.exit_code == 2 and out.read_text() == "keep"
