"""fit-fiber: the torsion table from a torsion test of the straight fibre (the specification, section 9).

An exact linear least-squares start and a nonlinear polish with uncertainties
(:mod:`tcpa.fitting.torsion`); the prediction per row is the torque (fixed end) or the free-end
rotation (free end) of the fitted fibre (:class:`tcpa.physics.fiber.StraightFiber`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tcpa.fitting.torsion import NAMES, fitted_names, linear_start, polish
from tcpa.io.data import read_torsion_csv
from tcpa.io.outputs import StageResult, Summary
from tcpa.io.results import Dataset, Timer
from tcpa.physics.fiber import StraightFiber

__all__ = ["NAMES", "FiberSummary", "fit_fiber"]


@dataclass
class FiberSummary(Summary):
    """The fit's 1-sigma uncertainty of each fitted parameter (dotted name -> value in its unit)
    and its wall time [s]. The fitted scene is the result's ``.toml`` sidecar."""

    uncertainty: dict[str, float]
    wall_time_s: float


def _rmse(resid_rows, rows) -> float:
    return float(np.sqrt(np.mean(resid_rows[rows] ** 2))) if rows.any() else float("nan")


def fit_fiber(scene, data_path: str | Path) -> StageResult[FiberSummary]:
    """Fit C_tot, C_3, zeta_C, zeta_C3 and tau_00 (Lambda given) to a torsion CSV."""
    with Timer() as timer:
        data = read_torsion_csv(data_path, scene)
        L = scene.torsion_test.length
        names = fitted_names(scene)
        start, status = linear_start(scene, data, names)
        params, sigma, sol = polish(scene, data, names, start)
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
        "data": {
            "test": Dataset(data.test.astype(str), ""),
            "temperature": Dataset(data.temperature, "C"),
            "rotation": Dataset(data.rotation, "rad"),
            "torque": Dataset(data.torque, "N m"),
        },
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
