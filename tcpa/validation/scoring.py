"""A validation fit and its scores: RMSE overall and per temperature, AIC and BIC, a held-out
RMSE, the data's own floor, and each parameter against its bounds and references.

Reported per dataset, reading and mechanism (:class:`ValidationFit`): RMSE [N] overall and per
temperature, every parameter with its reference value and whether it sits at a bound (within
0.1 % of the range), AIC and BIC (Gaussian errors, n rows, k free parameters), and a held-out
RMSE (fitted on every other strain point of each temperature, predicting the rest). Every fit is
also set against the data's own floor: the RMSE of a cubic in strain per temperature. A
prediction with non-finite points is reported as failed for those points (status), never as a
number.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from tcpa.fitting.fast import fit_fast
from tcpa.io.data import TensileData
from tcpa.solver.status import CONVERGED_STATUSES
from tcpa.validation.bounds import READINGS, LossObjective, bounds, mechanism_overrides, references, tau00_from_link
from tcpa.validation.datasets import RealDataset

__all__ = [
    "FittedParameter",
    "Score",
    "ValidationFit",
    "data_floor",
    "fit_one",
    "information",
    "score",
    "table",
    "verdict",
]


@dataclass(frozen=True)
class FittedParameter:
    """One fitted parameter: its dotted ``name``, ``value``, bounds ``low`` .. ``high``, whether
    it sits at a bound (within 0.1 % of the range), and the reference rigidities of the specimen
    (the scene's table; from the recorded modulus: NaN where not recorded)."""

    name: str
    value: float
    low: float
    high: float
    at_bound: bool
    reference_scene: float = math.nan
    reference_modulus: float = math.nan


@dataclass
class Score:
    """A prediction of a dataset scored: ``rmse_N`` overall (NaN if a point failed) and per
    temperature (key: the temperature as text), the prediction and status per row, and the
    parameters it was made with."""

    rmse_N: float
    rmse_per_T: dict[str, float]
    prediction: np.ndarray
    status: np.ndarray
    params: dict[str, float] = field(default_factory=dict)

    @property
    def failed_points(self) -> int:
        """Rows without a usable equilibrium."""
        return int((~(np.isfinite(self.prediction) & np.isin(self.status, CONVERGED_STATUSES))).sum())


@dataclass
class ValidationFit:
    """One dataset fitted under one reading and mechanism, with its scores (see the module)."""

    dataset: str
    reading: str
    mechanism: str
    rmse_N: float
    rmse_per_T: dict[str, float]
    slopes: dict[str, float]
    aic: float
    bic: float
    n: int
    k: int
    #: NaN where the caller did not ask for it (``fit_one(..., heldout=False)``).
    heldout_rmse_N: float
    floor_N: float
    tau_00_source: str
    params: list[FittedParameter]
    prediction: np.ndarray
    status: np.ndarray
    failed_points: int
    wall_time_s: float
    #: Which path evaluated the fit's objective (:attr:`~tcpa.fitting.objective.Objective.path`).
    evaluation_path: str = "python"

    @property
    def at_bound(self) -> list[str]:
        """The names of the parameters at a bound."""
        return [p.name for p in self.params if p.at_bound]

    @property
    def values(self) -> dict[str, float]:
        """The fitted values by name."""
        return {p.name: p.value for p in self.params}


def information(rss: float, n: int, k: int) -> tuple[float, float]:
    """(AIC, BIC) of a least-squares fit with Gaussian errors: residual sum of squares ``rss``,
    ``n`` rows, ``k`` free parameters (NaN when the fit has no finite positive rss)."""
    if not (math.isfinite(rss) and rss > 0):
        return math.nan, math.nan
    base = n * math.log(rss / n)
    return base + 2 * k, base + k * math.log(n)


def data_floor(data: TensileData) -> float:
    """The data's own floor [N]: the RMSE of a cubic in strain fitted to each temperature."""
    res = []
    for t in np.unique(data.temperature):
        rows = data.temperature == t
        x, y = data.strain[rows], data.values[rows]
        deg = min(3, rows.sum() - 1)
        res.append(y - np.polyval(np.polyfit(x, y, deg), x))
    r = np.concatenate(res)
    return float(np.sqrt(np.mean(r**2)))


def score(obj, params: dict[str, float], data: TensileData) -> Score:
    """The prediction of ``obj`` (an objective of ``data``) at ``params``, scored."""
    pred, st = obj.predict(params)
    ok = np.isfinite(pred) & np.isin(st, CONVERGED_STATUSES)
    res = np.where(ok, pred - data.values, np.nan)
    per_T = {
        f"{t:g}": (
            math.sqrt(float(np.mean(res[data.temperature == t] ** 2))) if ok[data.temperature == t].all() else math.nan
        )
        for t in np.unique(data.temperature)
    }
    rmse = math.sqrt(float(np.mean(res**2))) if ok.all() else math.nan
    return Score(rmse, per_T, pred, st, dict(params))


def _subset(d: TensileData, rows: np.ndarray) -> TensileData:
    return replace(d, temperature=d.temperature[rows], strain=d.strain[rows], force=d.force[rows])


def _every_other(d: TensileData) -> tuple[np.ndarray, np.ndarray]:
    """Rows of every other strain point per temperature (fit) and the rest (held out)."""
    fit, held = [], []
    for t in np.unique(d.temperature):
        rows = np.flatnonzero(d.temperature == t)
        rows = rows[np.argsort(d.strain[rows], kind="stable")]
        fit += list(rows[0::2])
        held += list(rows[1::2])
    return np.sort(np.array(fit)), np.sort(np.array(held))


def _heldout(base, data: TensileData, free: dict, starts: int, seed: int) -> float:
    """Fitted on every other strain point of each temperature, the RMSE [N] on the rest."""
    fr, hr = _every_other(data)
    fit_h = fit_fast(LossObjective(base, _subset(data, fr), free), seed=seed, starts=starts)
    ph, _ = LossObjective(base, _subset(data, hr), free).predict(fit_h.params)
    return math.sqrt(float(np.mean((ph - data.values[hr]) ** 2))) if np.isfinite(ph).all() else math.nan


def fit_one(
    ds: RealDataset,
    scene,
    data: TensileData,
    mechanism: str,
    reading: str,
    *,
    starts: int = 32,
    seed: int = 0,
    heldout: bool = True,
) -> ValidationFit:
    """One dataset under one reading and mechanism: the fit, its scores and the held-out check
    (a second fit, on every other strain point; ``heldout=False``: not made, for a caller that
    does not report it, and ``heldout_rmse_N`` is NaN)."""
    over = mechanism_overrides(mechanism, reading)
    tau00 = tau00_from_link(scene)
    if tau00 is not None:
        over["geometry.initial_internal_twist"] = tau00
    base = scene.with_values(over)
    free = bounds(base, mechanism, reading)
    t0 = time.perf_counter()
    obj = LossObjective(base, data, free)
    fit = fit_fast(obj, seed=seed, starts=starts)
    s = score(obj, fit.params, data)
    n, k = int(data.values.size), len(free)
    rss = float(np.sum((s.prediction - data.values) ** 2)) if math.isfinite(s.rmse_N) else math.nan
    aic, bic = information(rss, n, k)
    ref = references(base)
    params = []
    for name, (lo, hi) in free.items():
        v = fit.params[name]
        r = ref.get(name, {})
        at = min(abs(v - lo), abs(v - hi)) <= 1e-3 * (hi - lo)
        params.append(FittedParameter(name, v, lo, hi, bool(at), r.get("scene", math.nan), r.get("modulus", math.nan)))
    slopes = {k_: v for k_, v in obj.scene_values(fit.params).items() if k_.endswith("_slope")}
    return ValidationFit(
        dataset=ds.name,
        reading=reading,
        mechanism=mechanism,
        rmse_N=s.rmse_N,
        rmse_per_T=s.rmse_per_T,
        slopes=slopes,
        aic=aic,
        bic=bic,
        n=n,
        k=k,
        heldout_rmse_N=_heldout(base, data, free, starts, seed) if heldout else math.nan,
        floor_N=data_floor(data),
        tau_00_source="recorded link" if tau00 is not None else "fitted (no link recorded)",
        params=params,
        prediction=s.prediction,
        status=s.status,
        failed_points=s.failed_points,
        wall_time_s=time.perf_counter() - t0,
        evaluation_path=fit.path,
    )


def verdict(rows: list[ValidationFit]) -> dict[str, str]:
    """Per reading: which mechanism the data support by AIC, and how strongly (Akaike weights;
    a difference below 2 does not discriminate)."""
    out = {}
    for reading in READINGS:
        rs = [r for r in rows if r.reading == reading and math.isfinite(r.aic)]
        if not rs:
            out[reading] = "no mechanism fitted without failed points"
            continue
        rs.sort(key=lambda r: r.aic)
        w = np.exp(-0.5 * (np.array([r.aic for r in rs]) - rs[0].aic))
        w /= w.sum()
        if len(rs) == 1:
            out[reading] = f"{rs[0].mechanism} (the only one fitted)"
            continue
        d = rs[1].aic - rs[0].aic
        strength = (
            "the data do not discriminate"
            if d < 2
            else "weak support"
            if d < 4
            else "positive support"
            if d < 10
            else "strong support"
        )
        out[reading] = (
            f"{rs[0].mechanism} (AIC {rs[0].aic:.1f}; next {rs[1].mechanism} by "
            f"{d:.1f}: {strength}; Akaike weights "
            + ", ".join(f"{r.mechanism} {wi:.2f}" for r, wi in zip(rs, w, strict=True))
            + ")"
        )
    return out


def table(rows: list[ValidationFit]) -> list[dict]:
    """The summary table: one row per dataset, reading and mechanism.

    Parameters
    ----------
    rows : list of ValidationFit
        The fits.

    Returns
    -------
    list of dict
        The table's rows (RMSEs [N], the data's floor, AIC, BIC, the parameters at a bound).

    Raises
    ------
    None
        It only reads the fits.
    """
    return [
        {
            "dataset": r.dataset,
            "reading": r.reading,
            "mechanism": r.mechanism,
            "rmse_N": r.rmse_N,
            **{f"rmse_{t}C": v for t, v in r.rmse_per_T.items()},
            "heldout_N": r.heldout_rmse_N,
            "floor_N": r.floor_N,
            "x_floor": r.rmse_N / r.floor_N if r.floor_N > 0 else math.nan,
            "AIC": r.aic,
            "BIC": r.bic,
            "k": r.k,
            "at_bound": ",".join(p.split(".")[-1] for p in r.at_bound) or "-",
        }
        for r in rows
    ]
