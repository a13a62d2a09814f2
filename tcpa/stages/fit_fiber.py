"""fit-fiber: the torsion table from a torsion test of the straight fibre (MODEL.md section 9).

The torque is linear in five combinations of the parameters,

    K = (C_tot + zeta_C dT) w - Lambda/(1-Lambda) tau_00 zeta_C dT + (C_3 + zeta_C3 dT) w^2,

with ``w = Omega/L`` and ``dT = T - T_ref``, so a linear least-squares solve gives the exact
optimum; it starts a nonlinear least-squares polish in the table's own parameters, whose
Jacobian gives the uncertainties. Fixed-end rows compare torques; free-end rows ask the torque
at the measured rotation to vanish (the same equation, so both kinds weigh in N m).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from .. import fiber
from ..data import read_torsion_csv
from ..results import Dataset, Timer, write_result
from .common import StageResult, default_output, output_path

NAMES = {
    "material.torsional_rigidity": ("C_tot", "N m^2"),
    "material.cubic_torsional_rigidity": ("C_3", "N m^3"),
    "material.amorphous_rigidity_slope": ("zeta_C", "N m^2/C"),
    "material.cubic_rigidity_slope": ("zeta_C3", "N m^3/C"),
    "torsion_test.initial_internal_twist": ("tau_00", "rad/m"),
}


def _params_from_vector(names, v, base: fiber.FiberParams) -> fiber.FiberParams:
    d = dict(C_tot=base.C_tot, C_3=base.C_3, zeta_C=base.zeta_C, zeta_C3=base.zeta_C3, tau_00=base.tau_00)
    for n, x in zip(names, v):
        d[NAMES[n][0]] = x
    return fiber.FiberParams(crystallinity=base.crystallinity, T_ref=base.T_ref, **d)


def fit_fiber(scene, data_path: str | Path, out: str | Path | None = None, *, overwrite=False,
              command: str | None = None) -> StageResult:
    """Fit C_tot, C_3, zeta_C, zeta_C3 and tau_00 (Lambda given) to a torsion CSV."""
    out = output_path(out, overwrite, "fit-fiber")  # refused before the work if it exists
    with Timer() as timer:
        data = read_torsion_csv(data_path, scene)
        L = scene.torsion_test.length
        base = fiber.FiberParams.from_scene(scene)
        cubic = scene.model.torsion == "C"
        names = ["material.torsional_rigidity", "material.amorphous_rigidity_slope",
                 "torsion_test.initial_internal_twist"]
        if cubic:
            names[1:1] = ["material.cubic_torsional_rigidity"]
            names.append("material.cubic_rigidity_slope")
        lam = base.crystallinity
        w = data.rotation / L
        dT = data.temperature - base.T_ref
        # Linear solve in the coefficient combinations (exact start).
        cols = [w, w * dT, dT] + ([w * w, w * w * dT] if cubic else [])
        A = np.stack(cols, axis=1)
        kscale = max(np.max(np.abs(data.torque)), 1e-30)
        coef, *_ = np.linalg.lstsq(A / kscale, data.torque / kscale, rcond=None)
        a1, a2, a3 = coef[:3]
        status = "converged"
        if abs(a2) < 1e-300:
            status = "unidentifiable: no temperature dependence in the data (zeta_C = 0), tau_00 undetermined"
        start = {"material.torsional_rigidity": a1, "material.amorphous_rigidity_slope": a2,
                 "torsion_test.initial_internal_twist": (-a3 * (1 - lam) / (lam * a2)) if abs(a2) > 1e-300 else base.tau_00}
        if cubic:
            start["material.cubic_torsional_rigidity"] = coef[3]
            start["material.cubic_rigidity_slope"] = coef[4]
        x0 = np.array([start[n] for n in names])
        scale = np.where(np.abs(x0) > 0, np.abs(x0), 1.0)

        def resid(z):
            p = _params_from_vector(names, z * scale, base)
            return (fiber.torque(p, data.rotation, L, data.temperature) - data.torque) / kscale

        sol = least_squares(resid, x0 / scale, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15)
        x = sol.x * scale
        n, k = data.torque.size, len(names)
        dof = max(n - k, 1)
        s2 = float(np.sum(sol.fun**2)) / dof
        Jp = sol.jac / scale[None, :]
        try:
            cov = np.linalg.inv(Jp.T @ Jp) * s2
            sigma = np.sqrt(np.clip(np.diag(cov), 0, None)) * 1.0
        except np.linalg.LinAlgError:
            sigma = np.full(k, np.inf)
            status = "singular Jacobian: uncertainties unavailable"
        if not sol.success:
            status = f"no convergence: {sol.message}"
        params = dict(zip(names, map(float, x)))
        fitted = _params_from_vector(names, x, base)
        # Predictions of the measured quantity per row: torque (fixed end), rotation (free end).
        K_model = fiber.torque(fitted, data.rotation, L, data.temperature)
        rot_model, ok = fiber.free_rotation(fitted, L, data.temperature)
        pred = np.where(data.fixed, K_model, rot_model)
        if not ok[~data.fixed].all():
            status = "free-end rotation has no real root at some temperatures"
        resid_rows = np.where(data.fixed, K_model - data.torque, rot_model - data.rotation)
        rmse = {
            "torque_Nm": float(np.sqrt(np.mean(resid_rows[data.fixed] ** 2))) if data.fixed.any() else float("nan"),
            "rotation_rad": float(np.sqrt(np.mean(resid_rows[~data.fixed] ** 2))) if (~data.fixed).any() else float("nan"),
        }
    fitted_scene = scene.with_values(params)
    content = {
        "params": {k: v for k, v in params.items()},
        "uncertainty": {k: float(s) for k, s in zip(names, sigma)},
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
    path = write_result(out, "fit-fiber", content, scene=scene, inputs={"torsion": data_path},
                        wall_time_s=timer.elapsed, overwrite=overwrite, command=command)
    toml_path = path.with_suffix(".toml")
    if not toml_path.exists() or overwrite:
        tmp = toml_path.with_name(f".{toml_path.name}.tmp")
        tmp.write_text("# Fitted by tcpa fit-fiber from " + str(Path(data_path)) + "\n" + fitted_scene.to_toml())
        tmp.replace(toml_path)
    return StageResult("fit-fiber", status, path, params, pred, rmse,
                       summary={"uncertainty": dict(zip(names, map(float, sigma))), "wall_time_s": timer.elapsed,
                                "fitted_toml": str(toml_path)})


