"""sweep: the paper's design study (MODEL.md section 10).

For each geometry of a grid, scan loads, take the load of maximum work per fibre length
``w = R (sin alpha_cold - sin alpha_hot)`` [J/m], and report it with the load and the
actuation strain (stroke) at that maximum, and the stored energy per fibre length of the
unloaded rest state. Two maps: (SI, tau_00) at a fixed pitch ratio, and (P/d, SI) at a fixed
tau_00. A geometry whose every load fails is recorded with its status.
"""

from __future__ import annotations

import math
import resource
import time
from pathlib import Path

import numpy as np

from ..results import Dataset, write_result
from ..solver import Status
from .common import StageResult, apply_params, default_output
from .simulate import isobaric_work, stored_energy


def helix_of_design(spring_index, pitch_ratio, d: float):
    """(alpha_0 [rad], l_0 [m]) from SI = D/d and P/d (MODEL.md section 1)."""
    a = np.asarray(spring_index) * d / 2.0
    b = np.asarray(pitch_ratio) * d / (2.0 * math.pi)
    return np.arctan2(b, a), np.hypot(a, b)


def max_work_map(scene, spring_index, pitch_ratio, tau_00, loads):
    """Maximum work over ``loads`` at each geometry (arrays broadcast to one grid shape)."""
    d = scene.material.fiber_diameter
    SI, PD, TW = np.broadcast_arrays(np.asarray(spring_index, float), np.asarray(pitch_ratio, float),
                                     np.asarray(tau_00, float))
    a0, l0 = helix_of_design(SI, PD, d)
    res = isobaric_work(scene, loads, tau_00=TW, alpha_0=a0, l_0=l0)
    w = res["work_per_length"]
    valid = np.isfinite(w)
    wq = np.where(valid, w, -np.inf)
    i = np.argmax(wq, axis=-1)
    take = lambda arr: np.take_along_axis(arr, i[..., None], axis=-1)[..., 0]  # noqa: E731
    any_ok = valid.any(axis=-1)
    wmax = np.where(any_ok, take(wq), np.nan)
    load = np.where(any_ok, np.asarray(loads)[i], np.nan)
    stroke = np.where(any_ok, take(res["actuation_strain"]), np.nan)
    stable = np.where(any_ok, take(res["stable"]), False)
    # A geometry with no valid load keeps the status of its first failed point.
    first_bad = np.argmax(res["status"] != Status.CONVERGED, axis=-1)
    status = np.where(any_ok, Status.CONVERGED,
                      np.take_along_axis(res["status"], first_bad[..., None], axis=-1)[..., 0]).astype(np.int8)
    failed_points = int(np.sum(~valid))
    energy = stored_energy(scene, tau_00=TW, alpha_0=a0, l_0=l0)
    return {"max_work": wmax, "load_at_max": load, "stroke_at_max": stroke, "stable_at_max": stable,
            "status": status, "stored_energy": energy, "failed_points": failed_points,
            "equilibria": int(w.size * 2)}


def _grid(spec):
    lo, hi, n = spec
    return np.linspace(lo, hi, int(n))


def sweep(scene, params: dict | None = None, out: str | Path | None = None, *, spring_index=None,
          pitch_ratio=None, twist=None, loads: int | None = None, max_force: float | None = None,
          overwrite=False, command: str | None = None, inputs=None) -> StageResult:
    """Both design maps; grids from ``[sweep]`` unless given as (low, high, count)."""
    t0 = time.perf_counter()
    sc = apply_params(scene, params)
    sw = sc.sweep
    SI = _grid(spring_index or sw.spring_index)
    PD = _grid(pitch_ratio or sw.pitch_ratio)
    TW = _grid(twist or sw.twist)
    # Geometric load spacing: the load of maximum work falls from ~1 N to ~0.1 N across the
    # spring-index range, and a linear grid resolves the small loads poorly.
    fmax = max_force or sw.max_force
    R = np.geomspace(fmax * 1e-3, fmax, int(loads or sw.loads))
    ts = time.perf_counter()
    m1 = max_work_map(sc, SI[:, None], sw.pitch_ratio_fixed, TW[None, :], R)
    m2 = max_work_map(sc, SI[None, :], PD[:, None], sw.twist_fixed, R)
    solver_time = time.perf_counter() - ts
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    content = {
        "spring_index": Dataset(SI, "-"), "pitch_ratio": Dataset(PD, "-"), "tau_00": Dataset(TW, "rad/m"),
        "load": Dataset(R, "N"),
        "si_twist": {k: Dataset(v, u, {"dims": "spring_index, tau_00"}) for k, v, u in (
            ("max_work", m1["max_work"], "J/m"), ("load_at_max", m1["load_at_max"], "N"),
            ("stroke_at_max", m1["stroke_at_max"], "-"), ("stable_at_max", m1["stable_at_max"], ""),
            ("status", m1["status"], ""), ("stored_energy", m1["stored_energy"], "J/m"))},
        "pitch_si": {k: Dataset(v, u, {"dims": "pitch_ratio, spring_index"}) for k, v, u in (
            ("max_work", m2["max_work"], "J/m"), ("load_at_max", m2["load_at_max"], "N"),
            ("stroke_at_max", m2["stroke_at_max"], "-"), ("stable_at_max", m2["stable_at_max"], ""),
            ("status", m2["status"], ""), ("stored_energy", m2["stored_energy"], "J/m"))},
        "pitch_ratio_fixed": sw.pitch_ratio_fixed, "twist_fixed": sw.twist_fixed,
        "solver_time_s": solver_time, "peak_rss_MB": peak_mb,
        "equilibria": m1["equilibria"] + m2["equilibria"],
        "failed_points": m1["failed_points"] + m2["failed_points"],
    }
    out = Path(out) if out is not None else default_output("sweep")
    path = write_result(out, "sweep", content, scene=sc, inputs=inputs, wall_time_s=time.perf_counter() - t0,
                        overwrite=overwrite, command=command)
    summary = {"equilibria": content["equilibria"], "failed_points": content["failed_points"],
               "solver_time_s": solver_time, "peak_rss_MB": peak_mb,
               "geometries_without_result": int(np.sum(np.isnan(m1["max_work"])) + np.sum(np.isnan(m2["max_work"]))),
               "best_si_twist": _argmax_info(m1["max_work"], SI, TW, "spring_index", "tau_00"),
               "best_pitch_si": _argmax_info(m2["max_work"], PD, SI, "pitch_ratio", "spring_index")}
    return StageResult("sweep", "ok", path, dict(params or {}), summary=summary,
                       details={"si_twist": m1, "pitch_si": m2, "SI": SI, "PD": PD, "TW": TW})


def _argmax_info(w, ax0, ax1, n0, n1):
    if not np.isfinite(w).any():
        return {}
    i, j = np.unravel_index(np.nanargmax(w), w.shape)
    return {n0: float(ax0[i]), n1: float(ax1[j]), "max_work_J_per_m": float(w[i, j])}
