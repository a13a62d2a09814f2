"""The kernel's parameters of a batch of points, split into rows equal at every point and rows
that vary (see :class:`Params`), packed by name in a kernel's layout (:mod:`tcpa.kernel`)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Params(NamedTuple):
    """The kernel's per-point parameters, split: ``const`` (NP,) holds every row whose value is
    one for all points, ``var`` (nv, n) the rows ``rows`` (nv,) that vary per point. A batch at
    one temperature with one geometry varies in its load only: the kernel then reads one or two
    numbers per point instead of NP."""

    const: np.ndarray
    var: np.ndarray
    rows: np.ndarray
    n: int

    def take(self, idx: np.ndarray) -> "Params":
        return Params(self.const, self.var[:, idx], self.rows, len(idx))

    @property
    def args(self) -> tuple:
        return self.const, self.var, self.rows

    def full(self) -> np.ndarray:
        """The whole (NP, n) matrix."""
        P = np.repeat(self.const[:, None], self.n, axis=1)
        P[self.rows] = self.var
        return P


def one_value(a: np.ndarray) -> bool:
    """A scalar or a broadcast view of one value (no per-point storage)."""
    return a.ndim == 0 or all(st == 0 for st in a.strides)


def uniform(a: np.ndarray) -> bool:
    """One value for every point (a scalar, a broadcast view, or an array of equal entries)."""
    if a.size <= 1 or one_value(a):
        return True
    return bool(a.ndim == 1 and np.isfinite(a[0]) and (a == a[0]).all())


def pack(names: tuple[str, ...], values: dict) -> Params:
    """Assemble the parameters of the rows ``names`` (a kernel's layout) from ``values``
    (row name -> scalar or per-point array)."""
    missing = [k for k in names if k not in values]
    if missing:
        raise KeyError(f"no value for the parameter rows {missing}")
    cols = [np.asarray(values[k], dtype=float) for k in names]
    n = max(a.size for a in cols)
    const = np.array([a.flat[0] if a.size else np.nan for a in cols])
    rows = [j for j, a in enumerate(cols) if not uniform(a)]
    var = np.empty((len(rows), n))
    for j, k in enumerate(rows):
        var[j] = cols[k]
    return Params(const, var, np.array(rows, dtype=np.int64), n)
