"""Lab data in, as tidy CSV (one measurement per row, units in the column names).

Torsion test: ``test,temperature_C,rotation_rad,torque_Nm`` with ``test`` = ``fixed_end``
(torque measured at an imposed end rotation) or ``free_end`` (rotation measured at zero
torque; the torque cell may be empty or 0).

Tensile tests (DMA, isobaric, isometric): ``temperature_C,strain`` and one of ``force_N``,
``stress_Pa``, ``stress_MPa``. The scene's axial boundary condition says which was controlled:
force control means the strain was measured, displacement control means the force was.

Lines starting with ``#`` are comments. A malformed file is refused with the file, line and
column named.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tcpa.errors import DataError
from tcpa.io.paths import read_text


def _read_rows(path: Path) -> tuple[list[str], list[tuple[int, list[str]]]]:
    # utf-8-sig: a byte-order mark (Excel's "CSV UTF-8") is read, not taken as part of a name.
    text = read_text(path, "data", DataError)
    # Lines starting with '#' are comments (synthetic files say so in their first lines).
    rows = list(csv.reader(text.splitlines()))
    numbered = [
        (i + 1, r) for i, r in enumerate(rows) if any(c.strip() for c in r) and not r[0].lstrip().startswith("#")
    ]
    if not numbered:
        raise DataError(f"{path}: empty file (expected a header and at least one row)")
    (_, header), body = numbered[0], numbered[1:]
    header = [h.strip() for h in header]
    if not body:
        raise DataError(f"{path}: no data rows after the header")
    return header, body


def _read_header(path: Path, big: int = 1 << 20):
    """(header, rows) of a data file; for a file over ``big`` bytes only the header, with rows
    None (the bulk reader parses the rest)."""
    try:
        size = path.stat().st_size
    except OSError:
        size = 0
    if size <= big:
        return _read_rows(path)
    with open(path, encoding="utf-8-sig", errors="replace") as f:
        for line in f:
            if line.strip() and not line.lstrip().startswith("#"):
                return [h.strip() for h in next(csv.reader([line]))], None
    return _read_rows(path)  # no header line: let the full reader say so


def _number(path, line, col, cell, allow_empty=False) -> float:
    cell = cell.strip()
    if cell == "" and allow_empty:
        return 0.0
    try:
        v = float(cell)
    except ValueError:
        raise DataError(f"{path}:{line}: column '{col}': {cell!r} is not a number") from None
    if not math.isfinite(v):
        raise DataError(f"{path}:{line}: column '{col}': {cell!r} is not a finite number")
    return v


def _check_temperature(path, line, value, trange):
    lo, hi = trange
    if not (lo - 1e-9 <= value <= hi + 1e-9):
        raise DataError(
            f"{path}:{line}: column 'temperature_C': {value:g} C is outside the scene's "
            f"temperature range [{lo:g}, {hi:g}] C (set [temperatures] to cover it)"
        )


@dataclass
class TorsionData:
    """Rows of a torsion test, in file order. rotation [rad], torque [N m], temperature [C]."""

    path: Path
    test: np.ndarray  # "fixed_end" | "free_end"
    temperature: np.ndarray
    rotation: np.ndarray
    torque: np.ndarray

    @property
    def fixed(self) -> np.ndarray:
        return self.test == "fixed_end"


@dataclass
class TensileData:
    """Rows of a tensile test, in file order. strain [-], force [N], temperature [C].

    ``measured`` names the measured quantity ("strain" or "force").
    """

    path: Path
    temperature: np.ndarray
    strain: np.ndarray
    force: np.ndarray
    measured: str
    force_column: str

    @property
    def values(self) -> np.ndarray:
        return self.strain if self.measured == "strain" else self.force

    def states(self) -> list[float]:
        """The distinct temperatures, in order of first appearance."""
        u, first = np.unique(self.temperature, return_index=True)
        return [float(u[j]) for j in np.argsort(first, kind="stable")]


def _require(path, header, names):
    for n in names:
        if n not in header:
            raise DataError(f"{path}:1: missing column '{n}' (header is {','.join(header)})")


def read_torsion_csv(path: str | Path, scene=None) -> TorsionData:
    path = Path(path)
    header, body = _read_rows(path)
    cols = ["test", "temperature_C", "rotation_rad", "torque_Nm"]
    _require(path, header, cols)
    ix = {c: header.index(c) for c in cols}
    trange = scene.temperature_range if scene is not None else None
    tests, T, rot, K = [], [], [], []
    for line, row in body:
        if len(row) < len(header):
            raise DataError(f"{path}:{line}: {len(row)} cells, expected {len(header)}")
        kind = row[ix["test"]].strip()
        if kind not in ("fixed_end", "free_end"):
            raise DataError(f"{path}:{line}: column 'test': {kind!r} is not 'fixed_end' or 'free_end'")
        t = _number(path, line, "temperature_C", row[ix["temperature_C"]])
        if trange:
            _check_temperature(path, line, t, trange)
        r = _number(path, line, "rotation_rad", row[ix["rotation_rad"]])
        k = _number(path, line, "torque_Nm", row[ix["torque_Nm"]], allow_empty=kind == "free_end")
        if kind == "free_end" and k != 0.0:
            raise DataError(f"{path}:{line}: column 'torque_Nm': a free_end row is at zero torque (got {k:g})")
        tests.append(kind)
        T.append(t)
        rot.append(r)
        K.append(k)
    return TorsionData(path, np.array(tests), np.array(T), np.array(rot), np.array(K))


_FORCE_COLUMNS = {"force_N": 1.0, "stress_Pa": None, "stress_MPa": 1e6}


def _fast_columns(path: Path, names: list[str]) -> dict[str, np.ndarray] | None:
    """The named columns of a plain numeric CSV (comment lines ``#``), parsed in bulk; None when
    the file is not plain (a cell that is not a finite number, a short row, a byte-order mark
    or blank lines aside), so that the row-by-row reader names the file, line and column."""
    try:
        import pandas as pd

        df = pd.read_csv(
            path,
            comment="#",
            skip_blank_lines=True,
            skipinitialspace=True,
            encoding="utf-8-sig",
            dtype={n: float for n in names},
            engine="c",
        )
    except Exception:  # a cell that is not a number, a ragged row, ...
        return None
    df.columns = [c.strip() for c in df.columns]
    if any(n not in df.columns for n in names) or len(df) == 0:
        return None
    out = {}
    for n in names:
        v = df[n].to_numpy(dtype=float)
        if not np.isfinite(v).all():  # an empty cell, NaN or inf: the row reader names it
            return None
        out[n] = v
    return out


def read_tensile_csv(path: str | Path, scene) -> TensileData:
    path = Path(path)
    header, body = _read_header(path)
    _require(path, header, ["temperature_C", "strain"])
    present = [c for c in _FORCE_COLUMNS if c in header]
    if len(present) != 1:
        raise DataError(
            f"{path}:1: need exactly one of columns force_N, stress_Pa, stress_MPa (found {present or 'none'})"
        )
    fc = present[0]
    area = scene.fiber_area
    to_newton = 1.0 if fc == "force_N" else area * (1.0 if fc == "stress_Pa" else 1e6)
    measured = "strain" if scene.boundary.axial == "force" else "force"
    cols = _fast_columns(path, ["temperature_C", "strain", fc]) if body is None else None
    if cols is not None:
        lo, hi = scene.temperature_range
        T = cols["temperature_C"]
        if ((T >= lo - 1e-9) & (T <= hi + 1e-9)).all():
            return TensileData(path, T, cols["strain"], cols[fc] * to_newton, measured, fc)
    if body is None:  # not plain, or a temperature out of range: the row reader says where
        header, body = _read_rows(path)
    it, ie, iff = header.index("temperature_C"), header.index("strain"), header.index(fc)
    T, E, F = [], [], []
    for line, row in body:
        if len(row) < len(header):
            raise DataError(f"{path}:{line}: {len(row)} cells, expected {len(header)}")
        t = _number(path, line, "temperature_C", row[it])
        _check_temperature(path, line, t, scene.temperature_range)
        E.append(_number(path, line, "strain", row[ie]))
        F.append(_number(path, line, fc, row[iff]) * to_newton)
        T.append(t)
    return TensileData(path, np.array(T), np.array(E), np.array(F), measured, fc)
