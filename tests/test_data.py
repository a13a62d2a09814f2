"""Lab CSV readers: good files read in file order, malformed ones refused with file:line and column."""

import numpy as np
import pytest
from conftest import CONFIGS

import tcpa
from tcpa.io.data import DataError, read_tensile_csv, read_torsion_csv


@pytest.fixture
def dma():
    return tcpa.load_scene(CONFIGS / "dma.toml")


def write(tmp_path, text, name="d.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_tensile_reads_and_converts_stress(tmp_path, dma):
    p = write(tmp_path, "# a comment\ntemperature_C,strain,stress_MPa\n25,0.1,1.0\n62,0.2,2.0\n")
    d = read_tensile_csv(p, dma)
    area = np.pi * 1e-3**2 / 4
    np.testing.assert_allclose(d.force, [1e6 * area, 2e6 * area])
    assert d.measured == "strain" and d.states() == [25.0, 62.0]


def test_torsion_reads_both_tests(tmp_path):
    sc = tcpa.load_scene(CONFIGS / "torsion.toml")
    p = write(tmp_path, "test,temperature_C,rotation_rad,torque_Nm\nfixed_end,25,1.0,0.001\nfree_end,40,-0.3,\n")
    d = read_torsion_csv(p, sc)
    assert list(d.test) == ["fixed_end", "free_end"] and d.torque[1] == 0.0


@pytest.mark.parametrize(
    "text,where",
    [
        ("temperature_C,force_N\n25,1\n", ":1: missing column 'strain'"),
        ("temperature_C,strain,force_N\n25,abc,1\n", ":2: column 'strain': 'abc' is not a number"),
        ("temperature_C,strain,force_N\n25,0.1,1\n25,nan,1\n", ":3: column 'strain': 'nan' is not a finite number"),
        ("temperature_C,strain,force_N\n25,0.1,inf\n", ":2: column 'force_N'"),
        ("", "empty file"),
        ("temperature_C,strain,force_N\n", "no data rows"),
        ("temperature_C,strain,force_N\n95,0.1,1\n", ":2: column 'temperature_C': 95 C is outside"),
        ("temperature_C,strain,force_N,stress_Pa\n25,0.1,1,2\n", "exactly one of"),
        ("temperature_C,strain,force_N\n25,0.1\n", ":2: 2 cells, expected 3"),
    ],
)
def test_malformed_tensile_files_are_refused(tmp_path, dma, text, where):
    p = write(tmp_path, text)
    with pytest.raises(DataError) as e:
        read_tensile_csv(p, dma)
    assert str(p) in str(e.value) and where in str(e.value)


def test_malformed_torsion_files_are_refused(tmp_path):
    sc = tcpa.load_scene(CONFIGS / "torsion.toml")
    p = write(tmp_path, "test,temperature_C,rotation_rad,torque_Nm\nclamped,25,1,0.1\n")
    with pytest.raises(DataError, match=r":2: column 'test': 'clamped'"):
        read_torsion_csv(p, sc)
    p = write(tmp_path, "test,temperature_C,rotation_rad,torque_Nm\nfree_end,25,1,0.1\n")
    with pytest.raises(DataError, match=r":2: column 'torque_Nm'"):
        read_torsion_csv(p, sc)


def test_missing_file(tmp_path, dma):
    with pytest.raises(DataError, match="no such data file"):
        read_tensile_csv(tmp_path / "nope.csv", dma)
