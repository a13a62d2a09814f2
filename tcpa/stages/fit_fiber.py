"""fit-fiber: the torsion table from a torsion test of the straight fibre (the specification, section 9).

With fixed-end rows: an exact linear least-squares start and a nonlinear polish in torque with
uncertainties (:mod:`tcpa.fitting.torsion`), free-end rows beside them in rotation, each kind
weighted by its own noise. With free-end rows only (the record a lab typically has): a fit in
rotation of every mechanism, scored by AIC, the torque scale from the specimen (only ratios are
identified), and for a record in time its cycles, training, drift and loop
(:mod:`tcpa.fitting.fiber_record`); other fibres of the same material predicted from the fit.
The prediction per row is the torque (fixed end) or the free-end rotation (free end) of the
fitted fibre (:class:`tcpa.physics.fiber.StraightFiber`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tcpa.errors import DataError
from tcpa.fitting import fiber_record
from tcpa.fitting.cycles import DriftRow, LoopRow
from tcpa.fitting.fiber_record import FibreMechanismRow
from tcpa.fitting.torsion import NAMES, fitted_names, linear_start, polish
from tcpa.io.data import read_torsion_csv
from tcpa.physics.fiber import StraightFiber
from tcpa.results.files import Dataset, Timer
from tcpa.results.stage import Row, StageResult, Summary

__all__ = ["NAMES", "FiberSummary", "fit_fiber"]


@dataclass
class FiberSummary(Summary):
    """The fit's 1-sigma uncertainty of each fitted parameter (dotted name -> value in its unit)
    and its wall time [s]. The fitted scene is the result's ``.toml`` sidecar."""

    uncertainty: dict[str, float]
    wall_time_s: float
    #: What the data identify: "torque" (fixed-end rows) or "ratios" (free-end rows only).
    identified: str = "torque"
    #: Free-end records: the mechanisms compared (as validate reports them), the first heating,
    #: the drift and the loop per cycle, the reversible range [rad], the predicted fibres.
    mechanisms: list[FibreMechanismRow] = field(default_factory=list)
    training: dict | None = None
    drift: list[DriftRow] = field(default_factory=list)
    loops: list[LoopRow] = field(default_factory=list)
    range_rad: float = float("nan")
    predictions: list[FibrePredictionRow] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _rmse(resid_rows, rows) -> float:
    return float(np.sqrt(np.mean(resid_rows[rows] ** 2))) if rows.any() else float("nan")


def fit_fiber(
    scene,
    data_path: str | Path,
    *,
    cycles: str | None = None,
    zero: str | None = None,
    branches: str = "heating",
    mechanisms: str = "all",
    predict=(),
) -> StageResult[FiberSummary]:
    """Fit the torsion table (C_tot, C_3, zeta_C, zeta_C3 and tau_00; Lambda given) to a torsion
    test.

    A record of free-end rows only is fitted in rotation (module docstring).

    Parameters
    ----------
    scene : Scene
        The fibre and its ``[torsion_test]`` table.
    data_path : str or Path
        A torsion test: fixed-end and free-end rows, or a free-end record in time.
    cycles : str, optional
        The cycles of a free-end record fitted (``"2:"``; default: from the second cycle when
        there are two).
    zero : str, optional
        ``"per-branch"`` (the default for a record in time) or ``"none"``.
    branches : str
        ``"heating"``, ``"cooling"`` or ``"both"``.
    mechanisms : str
        ``"all"`` (each mechanism fitted and compared by AIC) or ``"scene"``.
    predict : sequence of (Scene, path)
        Other fibres of the same material, predicted from the fit.

    Returns
    -------
    StageResult[FiberSummary]
        The fitted parameters with their 1-sigma, the RMSE; for a free-end record the training,
        drift and loop per cycle, and the predictions. Its first line says "done" with what to
        read when a parameter sits at a bound or a ratio cannot be identified.

    Raises
    ------
    DataError
        A file that cannot be read; an unknown ``branches`` or ``zero``, or ``cycles`` that name
        none of the record's; ``predict`` given with a test that has fixed-end rows.
    """
    data = read_torsion_csv(data_path, scene)
    if not data.fixed.any():
        return _fit_free_end(scene, data, data_path, cycles, zero, branches, mechanisms, predict)
    if predict:
        raise DataError(f"{data_path}: --predict takes a free-end record (this test has fixed-end rows)")
    with Timer() as timer:
        L = scene.torsion_test.length
        names = fitted_names(scene)
        start, status = linear_start(scene, data, names)
        params, sigma, sol = polish(scene, data, names, start, weigh=True)
        if not np.isfinite(sigma).all():
            status = "singular Jacobian: uncertainties unavailable"
        if not sol.success:
            status = f"no convergence: {sol.message}"
        fitted_scene = scene.with_values(params)
        # Predictions of the measured quantity per row: torque (fixed end), rotation (free end).
        fib = StraightFiber(fitted_scene)
        K_model = fib.torque(data.rotation, L, data.temperature)
        rot_model, ok = fib.free_rotation(L, data.temperature)
        pred = np.where(data.fixed, K_model, rot_model)
        if not ok[~data.fixed].all():
            status = "free-end rotation has no real root at some temperatures"
        resid_rows = np.where(data.fixed, K_model - data.torque, rot_model - data.rotation)
        rmse = {"torque_Nm": _rmse(resid_rows, data.fixed), "rotation_rad": _rmse(resid_rows, ~data.fixed)}
    uncertainty = dict(zip(names, map(float, sigma), strict=True))
    content = {
        "params": dict(params),
        "uncertainty": uncertainty,
        "data": _data_group(data),
        "prediction": Dataset(pred, "N m (fixed_end rows) | rad (free_end rows)"),
        "residual": Dataset(resid_rows, "N m (fixed_end rows) | rad (free_end rows)"),
        "rmse_torque": rmse["torque_Nm"],
        "rmse_rotation": rmse["rotation_rad"],
        "status": status,
        "fitted_scene_toml": fitted_scene.to_toml(),
    }
    bad = {}
    if (~ok[~data.fixed]).any():
        bad["free-end rows without a real root (no predicted rotation)"] = int((~ok[~data.fixed]).sum())
    if status != "converged" and not status.startswith("free-end"):
        bad[f"fit: {status}"] = 1
    toml = "# Fitted by tcpa fit-fiber from " + str(Path(data_path)) + "\n" + fitted_scene.to_toml()
    return StageResult(
        "fit-fiber",
        status,
        FiberSummary(uncertainty, timer.elapsed),
        params,
        pred,
        rmse,
        failures=bad,
        total=int(data.torque.size),
        unit="data rows",
        content=content,
        sidecars={".toml": toml},
        provenance=dict(
            scene=scene,
            inputs={"torsion": data_path},
            wall_time_s=timer.elapsed,
            readings={"torsion": data.reading} if data.reading else None,
        ),
    )


def _data_group(data) -> dict:
    group = {
        "test": Dataset(data.test.astype(str), ""),
        "temperature": Dataset(data.temperature, "C"),
        "rotation": Dataset(data.rotation, "rad"),
        "torque": Dataset(data.torque, "N m"),
    }
    if data.time is not None:
        group["time"] = Dataset(data.time, "s")
    return group


@dataclass
class FibrePredictionRow(Row):
    """Another fibre predicted with the fitted law: its stored twist (predicted and from its own
    direct fit) [rad/m], the RMSE [rad] and % of its reversible range of the prediction and of
    the direct fit, its range [rad], and where its stored twist came from."""

    fibre: str
    tau_00_rad_per_m: float
    tau_00_direct_rad_per_m: float
    rmse_rad: float
    pct_of_range: float
    direct_rmse_rad: float
    direct_pct_of_range: float
    range_rad: float
    tau_00_from: str


def _prediction_rows(preds) -> list[FibrePredictionRow]:
    return [
        FibrePredictionRow(
            p.name,
            float(p.params["torsion_test.initial_internal_twist"]),
            float(p.direct.params["torsion_test.initial_internal_twist"]),
            p.rmse_rad,
            p.pct_of_range,
            p.direct.rmse_rad,
            p.direct.pct_of_range,
            p.range_rad,
            p.tau_00_source,
        )
        for p in preds
    ]


def _free_end_content(a, preds, data) -> dict:
    rec = a.record
    rows = rec.rows
    content = {
        "record": {
            "rows": Dataset(rows, ""),
            "observed": Dataset(rec.observed, "rad (zeroed: " + rec.zero + ")"),
            "model": Dataset(a.best.prediction, "rad (zeroed like the data)"),
            "branch_cycle": Dataset(np.array([b.cycle for b in a.parts], dtype=int), ""),
            "branch_kind": Dataset(np.array([b.kind for b in a.parts], dtype=str), ""),
            "branch_start": Dataset(np.array([int(b.rows[0]) for b in a.parts], dtype=int), ""),
            "branch_stop": Dataset(np.array([int(b.rows[-1]) for b in a.parts], dtype=int), ""),
            "fitted_cycles": Dataset(np.array(a.fitted_cycles, dtype=int), ""),
            "drift_cycle": Dataset(np.array([d["cycle"] for d in a.drift], dtype=int), ""),
            "drift_rad": Dataset(np.array([d["drift_rad"] for d in a.drift], dtype=float), "rad"),
            "loop_cycle": Dataset(np.array([d["cycle"] for d in a.loops], dtype=int), ""),
            "loop_area": Dataset(np.array([d["area_rad_C"] for d in a.loops], dtype=float), "rad C"),
            "loop_max_gap": Dataset(np.array([d["max_gap_rad"] for d in a.loops], dtype=float), "rad"),
            "range_rad": rec.range_rad,
            "zero": rec.zero,
        }
    }
    content["record"]["mechanisms"] = {
        f.mechanism.name: {
            "params": {k: v for k, v in f.params.items() if not isinstance(v, str)},
            "uncertainty": dict(f.uncertainty),
            "model": Dataset(f.prediction, "rad (zeroed like the data)"),
            "rmse_rad": f.rmse_rad,
            "pct_of_range": f.pct_of_range,
            "aic": f.aic,
            "k": f.k,
            "at_bound": ",".join(f.at_bound),
            "converged": bool(f.success),
            "chosen": f is a.best,
        }
        for f in a.fits
    }
    for k, p in enumerate(preds):
        content["record"][f"predict_{k}"] = {
            "name": p.name,
            "temperature": Dataset(p.record.temperature[p.record.rows], "C"),
            "observed": Dataset(p.record.observed, "rad"),
            "prediction": Dataset(p.prediction, "rad"),
            "direct": Dataset(p.direct.prediction, "rad"),
            "rmse_rad": p.rmse_rad,
            "pct_of_range": p.pct_of_range,
        }
    return content


def _relaxes(best) -> str:
    """What the first line says of a chosen mechanism whose stored twist relaxes ("" if not)."""
    if not best.mechanism.relax:
        return ""
    p = {k: float(best.params[k]) for k in ("material.relaxation_time", "material.relaxation_temperature",
                                             "material.relaxation_energy")}  # fmt: skip
    second = ""
    if best.mechanism.spectrum:
        w, r = (float(best.params[k]) for k in ("material.relaxation_weight_2", "material.relaxation_ratio_2"))
        second = f"; a second term of weight {w:.3g} at {r:.3g} of t_r"
    return (
        f"; the stored twist relaxes (t_r {p['material.relaxation_time']:.4g} s at "
        f"{p['material.relaxation_temperature']:g} C, E_a {p['material.relaxation_energy'] / 1e3:.4g} kJ/mol{second})"
    )


def _fit_free_end(scene, data, data_path, cycles, zero, branches, mechanisms, predict) -> StageResult[FiberSummary]:
    """A record of free-end rows only, fitted in rotation (module docstring)."""
    from tcpa.io.data import read_torsion_csv as read

    with Timer() as timer:
        a = fiber_record.analyse(scene, data, cycles=cycles, zero=zero, branches=branches, mechanisms=mechanisms)
        best = a.best
        preds = [
            fiber_record.predict(
                a, scene, sc_b, read(path_b, sc_b), Path(path_b).stem, cycles=cycles, zero=zero, branches=branches
            )  # fmt: skip
            for sc_b, path_b in predict
        ]
    params = {k: v for k, v in best.params.items()}
    fitted_scene = scene.with_values({**best.mechanism.options(), **params})
    from tcpa.fitting.free_end import model_rotation

    # Every row, its history carried (the lag; the relaxation of the stored twist, if fitted).
    rot_model, ok = model_rotation(fitted_scene, a.record, best.lag_s)
    uncertainty = {k: best.uncertainty.get(k, float("nan")) for k in params if k in best.uncertainty}
    status = "converged" if best.success else f"no convergence: {best.message}"
    caveat = (
        f"free-end only: ratios identified (zeta_C/C_am, tau_00 Lambda); C_tot given ({a.C_tot_source}), not fitted"
    )
    if best.at_bound:
        caveat += f"; at a bound: {', '.join(best.at_bound)} (a finding, not a success)"
    caveat += _relaxes(best)
    prediction_rows = _prediction_rows(preds)
    content = {
        "params": {k: v for k, v in params.items()},
        "uncertainty": uncertainty,
        "data": _data_group(data),
        "prediction": Dataset(np.where(ok, rot_model, np.nan), "rad (free-end rotation from the rest at T_ref)"),
        "rmse_rotation": best.rmse_rad,
        "rmse_pct_of_range": best.pct_of_range,
        "status": status,
        "identified": "ratios",
        "torque_scale": a.C_tot_source,
        "fitted_scene_toml": fitted_scene.to_toml(),
    }
    content.update(_free_end_content(a, preds, data))
    bad = {}
    if not best.success:
        bad[f"fit: {status}"] = 1
    toml = "# Fitted by tcpa fit-fiber from " + str(Path(data_path)) + "\n" + fitted_scene.to_toml()
    summary = FiberSummary(
        uncertainty,
        timer.elapsed,
        identified="ratios",
        mechanisms=a.table(),
        training=a.training,
        drift=a.drift,
        loops=a.loops,
        range_rad=a.record.range_rad,
        predictions=prediction_rows,
        notes=a.notes,
    )
    inputs = {"torsion": data_path, **{f"predict_{k}": p for k, (_, p) in enumerate(predict)}}
    return StageResult(
        "fit-fiber",
        status,
        summary,
        params,
        np.where(ok, rot_model, np.nan),
        {"rotation_rad": best.rmse_rad, "pct_of_range": best.pct_of_range},
        failures=bad,
        total=int(a.record.rows.size),
        unit="data rows",
        caveat=caveat,
        content=content,
        sidecars={".toml": toml},
        provenance=dict(
            scene=scene,
            inputs=inputs,
            wall_time_s=timer.elapsed,
            readings={"torsion": data.reading} if data.reading else None,
        ),
    )
