"""A tidy table rewritten as lab files write it: units in the names (grams-force, mN, mm, µN.m,
degrees, %), a unit row, a spreadsheet, no header, ``;`` with a decimal comma, a wide sheet of
one column pair per condition, a temperature log on its own time base, replicates. The tests
read each back (:mod:`tcpa.io.tables`) and compare it with the tidy table; ``tcpa make-synthetic
--lab`` writes the documented examples (SYNTHETIC, labelled so).
"""

from __future__ import annotations

import datetime
import re
from pathlib import Path
from typing import Any

import numpy as np

from tcpa.io.tables import ReadSpec

__all__ = ["FORMS", "replicate_spread", "write_form", "write_lab_examples", "write_wide"]
#: A spreadsheet's stored creation time (a fixed one: the same file on every regeneration).
_FIXED_TIME = datetime.datetime(2026, 1, 1)

#: How each tidy column is written in the "units" forms: (name, unit, factor from SI, offset).
_LAB = {
    "time_s": ("Time", "sec", 1.0, 0.0),
    "temperature_C": ("Temperature", "°C", 1.0, 0.0),
    "temperature_std_C": ("st dev", "", 1.0, 0.0),
    "rotation_rad": ("Rotation", "deg", 180.0 / np.pi, 0.0),
    "torque_Nm": ("Torque", "µN.m", 1e6, 0.0),
    "force_N": ("Force", "g", 1.0 / 9.80665e-3, 0.0),
    "force_std_N": ("st dev", "", 1.0 / 9.80665e-3, 0.0),
    "force_change_N": ("Force change", "mN", 1e3, 0.0),
    "force_change_std_N": ("st dev", "", 1e3, 0.0),
    "strain": ("Strain", "%", 100.0, 0.0),
    "strain_std": ("st dev", "", 100.0, 0.0),
    "displacement_m": ("Linear displacement", "mm", 1e3, 0.0),
    "displacement_std_m": ("st dev", "", 1e3, 0.0),
    "power_W": ("Power", "mW", 1e3, 0.0),
    "current_A": ("Current", "mA", 1e3, 0.0),
    "voltage_V": ("Voltage", "V", 1.0, 0.0),
    "stress_Pa": ("Stress", "MPa", 1e-6, 0.0),
}
#: The forms :func:`write_form` writes.
FORMS = ("grams", "mN", "kelvin", "unit_row", "xlsx", "no_header", "semicolon", "split_log", "replicates")


#: Columns that say where a row is (not measured), which replicates share: of a record in time,
#: its time and input; of a test of rows, its set points.
RECORD_KEYS = ("time_s", "cycle", "input", "power_W", "current_A", "voltage_V")
TEST_KEYS = ("temperature_C", "strain", "rotation_rad")


def replicate_spread(columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The spread ``s`` :func:`write_form` gives each measured column's replicates: 1 % of the
    column's largest magnitude, the same on every row (the expected ``_std`` column)."""
    keys = RECORD_KEYS if "time_s" in columns else TEST_KEYS
    out = {}
    for k, v in columns.items():
        if v.dtype.kind != "f" or k in keys or "_std" in k:
            continue
        out[k] = np.full(v.shape, 0.01 * float(np.max(np.abs(v))) if v.size else 0.0)
    return out


def _lab(columns: dict[str, np.ndarray], form: str) -> tuple[list[str], list[np.ndarray], list[str]]:
    """(names, values, units) of the columns in the form's units."""
    names, values, units = [], [], []
    for n, v in columns.items():
        if v.dtype.kind == "U" or n not in _LAB:
            names.append(n)
            values.append(v)
            units.append("")
            continue
        name, unit, f, off = _LAB[n]
        if form == "mN" and n.startswith("force"):
            unit, f = ("" if name == "st dev" else "mN"), 1e3
        if form == "kelvin" and n == "temperature_C":
            unit, off = "K", 273.15
        names.append(name)
        values.append(v * f + off)
        units.append(unit)
    return names, values, units


def _cell(v, decimal: str = ".") -> str:
    s = str(v) if isinstance(v, str) else repr(float(v))
    return s.replace(".", ",") if decimal == "," and not isinstance(v, str) else s


def _write_rows(path: Path, header, rows, delimiter=",", decimal=".", comment=None) -> Path:
    lines = [f"# {comment}"] if comment else []
    if header is not None:
        lines.append(delimiter.join(f'"{h}"' if delimiter in h or " " in h else h for h in header))
    lines += [delimiter.join(_cell(c, decimal) for c in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def write_form(
    columns: dict[str, np.ndarray], form: str, folder: Path, name: str, comment: str | None = None
) -> tuple[list[Path], ReadSpec]:
    """Write the tidy ``columns`` in ``form`` under ``folder``; returns (the files, the reading
    that reads them back: the first file is the one to read)."""
    folder = Path(folder)
    n = len(next(iter(columns.values())))
    if form in ("grams", "mN", "kelvin", "semicolon"):
        names, values, units = _lab(columns, form)
        header = [f"{a} ({u})" if u else a for a, u in zip(names, units, strict=True)]
        rows = [[v[k] for v in values] for k in range(n)]
        delimiter, decimal = (";", ",") if form == "semicolon" else (",", ".")
        return [_write_rows(folder / f"{name}-{form}.csv", header, rows, delimiter, decimal, comment)], ReadSpec()
    if form == "unit_row":
        names, values, units = _lab(columns, "grams")
        rows = [units] + [[v[k] for v in values] for k in range(n)]
        return [_write_rows(folder / f"{name}-unit-row.csv", names, rows, comment=comment)], ReadSpec()
    if form == "xlsx":
        import pandas as pd

        names, values, units = _lab(columns, "grams")
        header = [f"{a} ({u})" if u else a for a, u in zip(names, units, strict=True)]
        path = folder / f"{name}.xlsx"
        pd.DataFrame(dict(zip(header, values, strict=True))).to_excel(path, sheet_name="data", index=False)
        return [path], ReadSpec(sheet="data")
    if form == "no_header":
        rows = [[v[k] for v in columns.values()] for k in range(n)]
        return [_write_rows(folder / f"{name}-no-header.csv", None, rows, comment=comment)], ReadSpec(
            names=tuple(columns)
        )
    if form == "split_log":
        if "time_s" not in columns or "temperature_C" not in columns:
            raise ValueError("split_log needs time_s and temperature_C")
        main = {k: v for k, v in columns.items() if k != "temperature_C"}
        p_main = _write_rows(
            folder / f"{name}-record.csv",
            list(main),
            [[v[k] for v in main.values()] for k in range(n)],
            comment=comment,
        )
        t, T = columns["time_s"], columns["temperature_C"]
        # The camera's own time base: every record time, and more between and beyond (a log that
        # starts before and ends after); at the record's times its values are the temperatures.
        mid = 0.5 * (t[1:] + t[:-1])
        lt = np.concatenate([[t[0] - 1.0], t, mid, [t[-1] + 1.0]])
        lT = np.concatenate([[T[0]], T, 0.5 * (T[1:] + T[:-1]), [T[-1]]])
        order = np.argsort(lt, kind="stable")
        p_log = _write_rows(
            folder / f"{name}-camera.csv",
            ["Time (s)", "Temperature (°C)"],
            [[a, b] for a, b in zip(lt[order], lT[order], strict=True)],
            comment=comment,
        )
        return [p_main, p_log], ReadSpec(merge=str(p_log))
    if form == "replicates":
        # Three replicates v - s, v, v + s of each measured column (s: 1 % of its scale); their
        # mean is v and their standard deviation (n - 1) is s: see :func:`replicate_spread`.
        measured = set(replicate_spread(columns))
        kept = {k: v for k, v in columns.items() if not (k.endswith("_std_N") or "_std" in k)}
        paths = []
        for i, d in enumerate((-1.0, 0.0, 1.0), start=1):
            rep = {k: (v + d * replicate_spread(columns)[k] if k in measured else v) for k, v in kept.items()}
            rows = [[v[k] for v in rep.values()] for k in range(n)]
            paths.append(_write_rows(folder / f"{name}-rep{i}.csv", list(rep), rows, comment=comment))
        return paths, ReadSpec(replicates=tuple(str(p) for p in paths[1:]))
    raise ValueError(f"form {form!r}: one of {', '.join(FORMS)}")


def write_wide(runs: list[tuple[float, dict[str, np.ndarray]]], path: Path, comment: str | None = None) -> Path:
    """A summary sheet of runs sharing one time base: ``t (sec)``, then per run
    ``{P}W (mN)`` and ``st dev`` (force change and its standard deviation in mN)."""
    t = runs[0][1]["time_s"]
    for _, cols in runs:
        if not np.array_equal(cols["time_s"], t):
            raise ValueError("a summary sheet's runs share one time base")
    header = ["t (sec)"]
    values = [t]
    for P, cols in runs:
        header += [f"{P:g}W (mN)", "st dev"]
        values += [cols["force_change_N"] * 1e3, cols.get("force_change_std_N", np.zeros_like(t)) * 1e3]
    rows = [[v[k] for v in values] for k in range(t.size)]
    return _write_rows(Path(path), header, rows, comment=comment)


# ---- the documented examples (experiments/lab) -------------------------------------------------

_NOTE = "SYNTHETIC: {what}, rewritten from experiments/{src} (made by the tcpa model, not measured)."


def _record_jobs(ex: Path, muscle_length_m: float) -> list[tuple[str, Any]]:
    """(file name, writer(path)) of the documented records in time, made from the tidy SYNTHETIC
    examples under ``ex`` (the ``experiments`` folder)."""
    from tcpa.io.tables import read_table

    step = read_table(ex / "synthetic-thermal-step.csv").columns
    runs = [read_table(p).columns for p in sorted(ex.glob("synthetic-joule-isometric-*W.csv"))]
    joule = {round(float(c["power_W"].max()), 12): c for c in runs}
    powers = sorted(joule)
    t = step["time_s"]
    on = (step["current_A"] > 0).astype(float)

    def loadcell(p: Path) -> None:
        c = joule[0.3]
        force_g = (0.0098 + c["force_change_N"]) / 9.80665e-3
        _write_rows(
            p,
            ["Time (s)", "Force (g)", "Input Signal"],
            [[a, b, float(u > 0)] for a, b, u in zip(c["time_s"], force_g, c["power_W"], strict=True)],
            comment=_NOTE.format(
                what="a load cell's export at 0.3 W, 1 g pretension", src="synthetic-joule-isometric-0p3W.csv"
            ),
        )

    def encoder(p: Path) -> None:
        length = muscle_length_m
        x_mm = (step["strain"] - step["strain"][0]) * length * 1e3
        _write_rows(
            p,
            ["Time (s)", "Linear displacement (mm)", "Input Signal"],
            [[a, b, u] for a, b, u in zip(t, x_mm, on, strict=True)],
            comment=_NOTE.format(
                what=f"an encoder's export of the step (muscle length {length:.6g} m)", src="synthetic-thermal-step.csv"
            ),
        )

    def camera(p: Path) -> None:
        # The camera's own clock: 0.4 s frames from 0.3 s before the record to 0.5 s after it.
        lt = np.arange(t[0] - 0.3, t[-1] + 0.5, 0.4)
        _write_rows(
            p,
            ["Time (s)", "Temperature (°C)"],
            [[a, b] for a, b in zip(lt, np.interp(lt, t, step["temperature_C"]), strict=True)],
            comment=_NOTE.format(
                what="an IR camera's log of the step on its own clock", src="synthetic-thermal-step.csv"
            ),
        )

    def summary(p: Path) -> None:
        write_wide(
            [(P, joule[P]) for P in powers],
            p,
            comment=_NOTE.format(what="a summary sheet of the Joule runs", src="synthetic-joule-isometric-*W.csv"),
        )

    return [
        ("synthetic-loadcell-0p3W.csv", loadcell),
        ("synthetic-encoder-step.csv", encoder),
        ("synthetic-camera-step.csv", camera),
        ("synthetic-summary-joule.csv", summary),
    ]


def _test_jobs(ex: Path) -> list[tuple[str, Any]]:
    """(file name, writer(path)) of the documented tests of rows (torsion, tensile)."""
    from tcpa.io.tables import read_table

    torsion = read_table(ex / "synthetic-torsion.csv").columns
    dma = read_table(ex / "synthetic-dma-B2.csv").columns

    def rheometer(p: Path) -> None:
        import pandas as pd

        fixed = (torsion["test"] == "fixed_end") & (torsion["temperature_C"] == 25.0)
        phi, K = torsion["rotation_rad"][fixed], torsion["torque_Nm"][fixed]
        rows = [["s", "rad", "µm", "µN.m", "N"]]
        rows += [
            [float(k), float(a), 1000.0, float(b) * 1e6, 0.01] for k, (a, b) in enumerate(zip(phi, K, strict=True))
        ]
        frame = pd.DataFrame(rows, columns=["Time", "Displacement", "Gap", "Torque", "Axial force"])
        note = pd.DataFrame(
            {"note": [_NOTE.format(what="a rheometer's torsion run at 25 C", src="synthetic-torsion.csv")]}
        )
        with pd.ExcelWriter(p, engine="openpyxl") as w:
            frame.to_excel(w, sheet_name="Run 1", index=False)
            note.to_excel(w, sheet_name="about", index=False)
            w.book.properties.created = w.book.properties.modified = _FIXED_TIME
        _fix_zip_times(p)

    def no_header(p: Path) -> None:
        rows = [[v[k] for v in torsion.values()] for k in range(torsion["test"].size)]
        _write_rows(
            p, None, rows, comment=_NOTE.format(what="the torsion test without a header", src="synthetic-torsion.csv")
        )

    def replicate(i: int):
        def write(p: Path) -> None:
            spread = 0.01 * float(np.max(np.abs(dma["strain"])))
            d = (-1.0, 0.0, 1.0)[i - 1]
            rows = [
                [a, b * 100.0, c * 1e3]
                for a, b, c in zip(dma["temperature_C"], dma["strain"] + d * spread, dma["force_N"], strict=True)
            ]
            _write_rows(
                p,
                ["Temperature (°C)", "Strain (%)", "Force (mN)"],
                rows,
                delimiter=";",
                decimal=",",
                comment=_NOTE.format(what=f"replicate {i} of 3 of the tensile test", src="synthetic-dma-B2.csv"),
            )

        return write

    return [
        ("synthetic-rheometer-torsion.xlsx", rheometer),
        ("synthetic-torsion-no-header.csv", no_header),
        *[(f"synthetic-dma-B2-rep{i}.csv", replicate(i)) for i in (1, 2, 3)],
    ]


def _fix_zip_times(path: Path) -> None:
    """A workbook's zip entries stamped with :data:`_FIXED_TIME` (not the clock): the same bytes
    on every regeneration, so the sha256 ``tcpa data inspect`` prints stays what the docs show."""
    import zipfile

    with zipfile.ZipFile(path) as z:
        entries = [(i, z.read(i.filename)) for i in z.infolist()]
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for info, data in entries:
            if info.filename == "docProps/core.xml":  # openpyxl stamps the save time as modified
                stamp = _FIXED_TIME.strftime("%Y-%m-%dT%H:%M:%SZ").encode()
                data = re.sub(rb"(<dcterms:modified[^>]*>)[^<]*", rb"\g<1>" + stamp, data)
            fixed = zipfile.ZipInfo(info.filename, date_time=_FIXED_TIME.timetuple()[:6])
            fixed.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(fixed, data)


def write_lab_examples(
    examples: str | Path, out: str | Path, muscle_length_m: float, overwrite: bool = False
) -> list[Path]:
    """Write the documented lab examples (``experiments/lab``, SYNTHETIC) from the tidy examples
    in ``examples``; refuses to replace a file without ``overwrite``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fn in _record_jobs(Path(examples), muscle_length_m) + _test_jobs(Path(examples)):
        p = out / name
        if p.exists() and not overwrite:
            raise FileExistsError(f"{p} exists; pass --overwrite to regenerate it")
        tmp = p.with_name(f".tmp-{name}")
        fn(tmp)
        tmp.replace(p)
        paths.append(p)
    return paths
