"""A free-end torsion record in time, in cycles: heating and cooling branches, training, drift
and the heating-against-cooling loop.

A twisted, annealed fibre heated and cooled with its end free rotates as it softens. A lab's
record of it (rotation and temperature logged each second) has a shape of its own:

- the first heating (often a long hold near the top) rotates the fibre for good: training, or
  annealing, not the reversible actuation;
- each later heating gives a smooth, reversible untwist, and each cycle leaves a small
  permanent rotation (drift);
- cooling does not retrace heating (a loop).

:func:`branches` splits a record into heating and cooling branches, by its ``cycle`` column or at
the turning points of its temperature; :func:`zeroed` puts each branch at zero at its own cold
start, so the drift does not enter a fit; :func:`drift`, :func:`loops` and :func:`training`
report the rest. Rotations in rad, temperatures in C, times in s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tcpa.errors import DataError
from tcpa.results.stage import Row, columns

__all__ = [
    "Branch",
    "branches",
    "cold_rows",
    "cold_value",
    "cycle_filter",
    "drift",
    "loops",
    "reversible_range",
    "training",
    "zero_temperature",
    "zeroed",
]

#: A turning point of the temperature is taken once it has moved back by this fraction of the
#: record's range (so the noise of a hold is not a turning point).
TURN_FRACTION = 0.3
#: A branch's cold start: its rows within this fraction of its temperature span of its coldest.
COLD_FRACTION = 0.03


@dataclass(frozen=True)
class Branch:
    """One heating or cooling branch: its cycle (1 the first heating and the cooling after it),
    ``kind`` ("heating" | "cooling") and its rows (indices into the record, in time order)."""

    cycle: int
    kind: str
    rows: np.ndarray

    @property
    def label(self) -> str:
        return f"cycle {self.cycle} {self.kind}"


def _turns(T: np.ndarray, fraction: float) -> list[int]:
    """Indices of the temperature's turning points (maxima and minima), confirmed once it has
    moved back by ``fraction`` of its range."""
    span = float(np.ptp(T))
    step = fraction * span
    out: list[int] = []
    rising: bool | None = None
    ext_i = 0
    for i in range(1, T.size):
        if rising is None:
            if T[i] - T[0] > step:
                rising = True
                ext_i = int(np.argmin(T[: i + 1]))
                if ext_i > 0:
                    out.append(ext_i)
                ext_i = i
            elif T[0] - T[i] > step:
                rising = False
                ext_i = int(np.argmax(T[: i + 1]))
                if ext_i > 0:
                    out.append(ext_i)
                ext_i = i
            continue
        if rising:
            if T[i] >= T[ext_i]:
                ext_i = i
            elif T[ext_i] - T[i] > step:
                out.append(ext_i)
                rising, ext_i = False, i
        else:
            if T[i] <= T[ext_i]:
                ext_i = i
            elif T[i] - T[ext_i] > step:
                out.append(ext_i)
                rising, ext_i = True, i
    return out


def branches(temperature, cycle=None, *, fraction: float = TURN_FRACTION) -> tuple[list[Branch], list[str]]:
    """The heating and cooling branches of a record, and notes on what was left out.

    With a ``cycle`` column each cycle splits at its hottest row; without one, the record splits
    at its temperature's turning points and the cycles are counted from the first heating (a
    cooling before it is left out, said in the notes)."""
    T = np.asarray(temperature, dtype=float)
    notes: list[str] = []
    out: list[Branch] = []
    if cycle is not None:
        c = np.asarray(cycle)
        for k in sorted(set(c.tolist())):
            rows = np.flatnonzero(c == k)
            top = int(rows[np.argmax(T[rows])])
            heat, cool = rows[rows <= top], rows[rows >= top]
            if heat.size >= 2:
                out.append(Branch(int(k), "heating", heat))
            if cool.size >= 2:
                out.append(Branch(int(k), "cooling", cool))
        return out, notes
    cuts = [0, *_turns(T, fraction), T.size - 1]
    k = 0
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        rows = np.arange(a, b + 1)
        if rows.size < 2:
            continue
        kind = "heating" if T[b] > T[a] else "cooling"
        if kind == "heating":
            k += 1
        if k == 0:
            notes.append(f"rows {a + 1}-{b + 1}: a cooling before the first heating, left out")
            continue
        out.append(Branch(k, kind, rows))
    return out, notes


def cycle_filter(spec: str | None, cycles: list[int]) -> list[int]:
    """The cycles a ``--cycles`` text selects: ``"2:"`` (from 2 on), ``"2:4"`` (2 to 4),
    ``"1,3"``, ``"all"``; None is ``"2:"`` when there are two cycles or more, else all."""
    have = sorted(set(cycles))
    if spec is None:
        spec = "2:" if len(have) >= 2 else "all"
    spec = spec.strip()
    if spec == "all":
        return have
    try:
        if ":" in spec:
            lo, hi = spec.split(":", 1)
            a = int(lo) if lo.strip() else have[0]
            b = int(hi) if hi.strip() else have[-1]
            chosen = [c for c in have if a <= c <= b]
        else:
            want = {int(x) for x in spec.split(",")}
            chosen = [c for c in have if c in want]
    except ValueError:
        raise DataError(f"--cycles {spec!r}: expected 'all', 'N:', 'N:M' or 'N,M,...'") from None
    if not chosen:
        raise DataError(f"--cycles {spec!r}: the record's cycles are {', '.join(map(str, have))}: none chosen")
    return chosen


def cold_rows(temperature, rows: np.ndarray, fraction: float = COLD_FRACTION) -> np.ndarray:
    """A branch's cold start: its rows within ``fraction`` of its span of its coldest."""
    T = np.asarray(temperature, dtype=float)[rows]
    lo, span = float(T.min()), float(np.ptp(T))
    return rows[T <= lo + fraction * span]


def zero_temperature(temperature, parts: list[Branch]) -> float:
    """The temperature every branch is zeroed at: the warmest of the branches' coldest (so each
    reaches it, or nearly)."""
    T = np.asarray(temperature, dtype=float)
    return float(max(T[b.rows].min() for b in parts))


def cold_value(values, temperature, b: Branch, at: float) -> float:
    """A branch's value at its cold start: the line through its cold rows (:func:`cold_rows`)
    at temperature ``at`` (their mean where their temperature does not vary), so that branches
    whose cold rows hold different temperatures are zeroed at the same one."""
    v = np.asarray(values, dtype=float)
    T = np.asarray(temperature, dtype=float)
    rows = cold_rows(T, b.rows)
    if rows.size >= 2 and np.ptp(T[rows]) > 1e-9:
        slope, icpt = np.polyfit(T[rows], v[rows], 1)
        return float(slope * at + icpt)
    return float(np.mean(v[rows]))


def zeroed(values, temperature, parts: list[Branch]) -> np.ndarray:
    """``values`` of each branch less its value at its cold start, all at one temperature
    (:func:`cold_value` at :func:`zero_temperature`); NaN outside the branches."""
    v = np.asarray(values, dtype=float)
    out = np.full(v.shape, np.nan)
    if not parts:
        return out
    at = zero_temperature(temperature, parts)
    for b in parts:
        out[b.rows] = v[b.rows] - cold_value(v, temperature, b, at)
    return out


def reversible_range(values, temperature, parts: list[Branch]) -> float:
    """The reversible rotation: the median over the heating branches of ``parts`` of the zeroed
    rotation's range (of the cooling branches when there is no heating)."""
    z = zeroed(values, temperature, parts)
    heat = [b for b in parts if b.kind == "heating"] or parts
    return float(np.median([np.ptp(z[b.rows]) for b in heat]))


@dataclass
class DriftRow(Row):
    """The permanent rotation one cycle leaves [rad] and in % of the reversible range, and (the
    ``*_model`` columns, once known) the fitted model's of the same history."""

    cycle: int
    drift_rad: float
    drift_pct_of_range: float
    model: dict = columns()


@dataclass
class LoopRow(Row):
    """One cycle's heating-against-cooling loop: its area [rad C], its largest gap at equal
    temperature [rad] and where [C], and (the ``*_model`` columns, once known) the fitted
    model's."""

    cycle: int
    area_rad_C: float
    max_gap_rad: float
    max_gap_at_C: float
    model: dict = columns()


def drift(values, temperature, parts: list[Branch], scale: float) -> list[DriftRow]:
    """The permanent rotation each cycle leaves: its heating's cold start to the next cycle's
    (or to its own cooling's cold end for the last), in rad and in % of ``scale``."""
    heat = {b.cycle: b for b in parts if b.kind == "heating"}
    cool = {b.cycle: b for b in parts if b.kind == "cooling"}
    at = zero_temperature(temperature, parts)
    out = []
    for c in sorted(heat):
        start = cold_value(values, temperature, heat[c], at)
        if c + 1 in heat:
            end = cold_value(values, temperature, heat[c + 1], at)
        elif c in cool:
            end = cold_value(values, temperature, cool[c], at)
        else:
            continue
        d = end - start
        out.append(DriftRow(c, d, 100.0 * d / scale if scale else float("nan")))
    return out


def _on_grid(T: np.ndarray, v: np.ndarray, edges: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """A branch's values on ``grid``: means per temperature bin, placed at the bin's mean
    temperature (so a branch sampled unevenly within a bin is not biased), interpolated."""
    idx = np.digitize(T, edges) - 1
    tb, vb = [], []
    for k in range(edges.size - 1):
        m = idx == k
        if m.any():
            tb.append(float(np.mean(T[m])))
            vb.append(float(np.mean(v[m])))
    if len(tb) < 2:
        return np.full(grid.shape, np.nan)
    return np.interp(grid, tb, vb, left=np.nan, right=np.nan)


def loops(values, temperature, parts: list[Branch], bins: int = 40) -> list[LoopRow]:
    """Per cycle with both branches: the heating-against-cooling loop of the zeroed rotation,
    its area (the integral over temperature of cooling minus heating, rad C) and its largest
    gap at equal temperature [rad] (and where, C), on ``bins`` temperature bins of the range
    both branches cover."""
    T = np.asarray(temperature, dtype=float)
    z = zeroed(values, T, parts)
    heat = {b.cycle: b for b in parts if b.kind == "heating"}
    cool = {b.cycle: b for b in parts if b.kind == "cooling"}
    out = []
    for c in sorted(set(heat) & set(cool)):
        h, k = heat[c].rows, cool[c].rows
        lo, hi = max(T[h].min(), T[k].min()), min(T[h].max(), T[k].max())
        if not hi > lo:
            continue
        edges = np.linspace(lo, hi, bins + 1)
        mid = 0.5 * (edges[1:] + edges[:-1])
        gap = _on_grid(T[k], z[k], edges, mid) - _on_grid(T[h], z[h], edges, mid)
        ok = np.isfinite(gap)
        if not ok.any():
            continue
        j = int(np.nanargmax(np.abs(gap)))
        out.append(LoopRow(c, float(np.sum(gap[ok]) * (edges[1] - edges[0])), float(gap[j]), float(mid[j])))
    return out


def training(values, temperature, time, parts: list[Branch], scale: float) -> dict | None:
    """The first heating (cycle 1), reported apart: its rotation from its cold start to its
    top, what it left for good (its cold start to the next heating's), in rad and % of
    ``scale``, and how long it held within 5 % of its top temperature [s]."""
    heat = [b for b in parts if b.kind == "heating"]
    if not heat or heat[0].cycle != 1:
        return None
    b = heat[0]
    v = np.asarray(values, dtype=float)
    T = np.asarray(temperature, dtype=float)
    at = zero_temperature(T, parts)
    start = cold_value(v, T, b, at)
    top = b.rows[-1]
    out = {
        "rotation_rad": float(v[top] - start),
        "top_C": float(T[b.rows].max()),
        "permanent_rad": float("nan"),
        "permanent_pct_of_range": float("nan"),
        "hold_s": float("nan"),
    }
    if len(heat) > 1:
        perm = cold_value(v, T, heat[1], at) - start
        out["permanent_rad"] = perm
        out["permanent_pct_of_range"] = 100.0 * perm / scale if scale else float("nan")
    if time is not None:
        t = np.asarray(time, dtype=float)
        rows = np.concatenate([b.rows] + [c.rows for c in parts if c.cycle == 1 and c.kind == "cooling"])
        span = float(np.ptp(T[rows]))
        hot = rows[T[rows] >= T[rows].max() - 0.05 * span]
        out["hold_s"] = float(t[hot].max() - t[hot].min()) if hot.size else 0.0
    return out
