"""Lab data in: torsion and tensile tests as the stages take them.

The tidy form has one measurement per row and the units in the column names:

- torsion test: ``test,temperature_C,rotation_rad,torque_Nm`` with ``test`` = ``fixed_end``
  (torque measured at an imposed end rotation) or ``free_end`` (rotation measured at zero
  torque; the torque cell may be empty or 0); a record of free-end rows only may leave out
  ``test`` and ``torque_Nm``, and carry ``time_s`` and ``cycle``;
- tensile tests (DMA, isobaric, isometric): ``temperature_C,strain`` and one of ``force_N``,
  ``stress_Pa``, ``stress_MPa``. The scene's axial boundary condition says which was controlled:
  force control means the strain was measured, displacement control means the force was.

Lines starting with ``#`` are comments. A file in any other form (units in its names or in a
unit row, other names, a spreadsheet, ``;`` and a decimal comma, no header, a merged log,
replicates) is read through :mod:`tcpa.io.tables` by the scene's ``[data]`` table. A malformed
file is refused with the file, line and column named.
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
    """Rows of a torsion test, in file order: ``test`` ("fixed_end" | "free_end"), temperature
    [C], rotation [rad], torque [N m]; for a record in time, ``time`` [s] and ``cycle`` (None
    where the file has none); ``reading``: how the file was read (:mod:`tcpa.io.tables`)."""

    path: Path
    test: np.ndarray
    temperature: np.ndarray
    rotation: np.ndarray
    torque: np.ndarray
    time: np.ndarray | None = None
    cycle: np.ndarray | None = None
    reading: dict | None = None
    lines: np.ndarray | None = None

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
    #: How the file was read, when it was not a tidy CSV (:mod:`tcpa.io.tables`).
    reading: dict | None = None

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
    """A torsion test (module docstring), in any form the scene's ``[data]`` table reads."""
    from tcpa.io.tables import ReadSpec, read_table, spec_of

    path = Path(path)
    t = read_table(path, spec_of(scene) if scene is not None else ReadSpec())
    for n in ("temperature_C", "rotation_rad"):
        if n not in t.columns:
            header = ", ".join(c["column"] for c in t.reading["columns"]) + (
                ", " + ", ".join(t.reading.get("ignored", [])) if t.reading.get("ignored") else ""
            )
            raise DataError(f"{path}:1: missing column '{n}' (header is {header})")
    n = t.rows
    if "test" in t.columns:
        tests = t.columns["test"]
    elif "torque_Nm" in t.columns:
        raise DataError(f"{path}: a torsion test with a torque column needs a 'test' column (fixed_end or free_end)")
    else:
        tests = np.full(n, "free_end")
    bad = np.flatnonzero(~np.isin(tests, ("fixed_end", "free_end")))
    if bad.size:
        raise DataError(
            f"{path}:{t.lines[bad[0]]}: column 'test': {str(tests[bad[0]])!r} is not 'fixed_end' or 'free_end'"
        )
    T = _finite(t, "temperature_C")
    if scene is not None:
        for k in np.flatnonzero((T < scene.temperature_range[0] - 1e-9) | (T > scene.temperature_range[1] + 1e-9))[:1]:
            _check_temperature(path, t.lines[k], float(T[k]), scene.temperature_range)
    rot = _finite(t, "rotation_rad")
    K = t.columns.get("torque_Nm", np.zeros(n)).copy()
    free = tests == "free_end"
    fixed_empty = ~np.isfinite(K) & ~free
    if fixed_empty.any():
        k = int(np.flatnonzero(fixed_empty)[0])
        raise DataError(f"{path}:{t.lines[k]}: column 'torque_Nm': a fixed_end row needs its torque")
    K[free & ~np.isfinite(K)] = 0.0
    nonzero = free & (K != 0.0)
    if nonzero.any():
        k = int(np.flatnonzero(nonzero)[0])
        raise DataError(f"{path}:{t.lines[k]}: column 'torque_Nm': a free_end row is at zero torque (got {K[k]:g})")
    time = _finite(t, "time_s") if "time_s" in t.columns else None
    cycle = _finite(t, "cycle").astype(int) if "cycle" in t.columns else None
    return TorsionData(path, np.asarray(tests), T, rot, K, time, cycle, t.reading, t.lines)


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


def _plain_tidy(path: Path, scene, required: tuple[str, ...]) -> bool:
    """A CSV in the tidy form read with nothing asked of ``[data]`` (the fast, exact path)."""
    from tcpa.io.tables import spec_of

    if path.suffix.lower() in (".xlsx", ".xlsm", ".xls") or not spec_of(scene).plain:
        return False
    try:
        with open(path, encoding="utf-8-sig", errors="replace") as f:
            for line in f:
                if line.strip() and not line.lstrip().startswith("#"):
                    names = [h.strip() for h in next(csv.reader([line]))]
                    return all(n in names for n in required)
    except OSError:
        return True  # the tidy reader says why it cannot be read
    return True


def read_tensile_csv(path: str | Path, scene) -> TensileData:
    """A tensile test (module docstring): a tidy CSV, or any lab file the scene's ``[data]``
    table says how to read."""
    path = Path(path)
    if not _plain_tidy(path, scene, ("temperature_C", "strain")):
        return _tensile_from_table(path, scene)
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


def _finite(table, name: str, allow_nan: bool = False) -> np.ndarray:
    """A tidy column, refused (file, line, the file's column) where a cell is empty."""
    v = table.columns[name]
    if not allow_nan and not np.isfinite(v).all():
        k = int(np.flatnonzero(~np.isfinite(v))[0])
        col = next((c["column"] for c in table.reading["columns"] if c["tidy"] == name), name)
        raise DataError(f"{table.path}:{table.lines[k]}: column {col!r}: an empty cell")
    return v


def _tensile_from_table(path: Path, scene) -> TensileData:
    from tcpa.io.tables import read_table, spec_of

    t = read_table(path, spec_of(scene))
    missing = [n for n in ("temperature_C", "strain") if n not in t.columns]
    forces = [n for n in ("force_N", "stress_Pa") if n in t.columns]
    if missing or len(forces) != 1:
        got = ", ".join(f"{c['column']} ({c['role']})" for c in t.reading["columns"]) or "none"
        need = ", ".join(f"'{n}'" for n in missing) if missing else "exactly one of a force or a stress"
        raise DataError(f"{path}:1: missing column {need} (read: {got}; map a column with [data.columns])")
    T = _finite(t, "temperature_C")
    lo, hi = scene.temperature_range
    for k in np.flatnonzero((T < lo - 1e-9) | (T > hi + 1e-9))[:1]:
        _check_temperature(path, t.lines[k], float(T[k]), scene.temperature_range)
    fc = forces[0]
    F = _finite(t, fc) * (1.0 if fc == "force_N" else scene.fiber_area)
    measured = "strain" if scene.boundary.axial == "force" else "force"
    return TensileData(path, T, _finite(t, "strain"), F, measured, fc, t.reading)
