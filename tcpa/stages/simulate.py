"""simulate-dma and simulate-isobaric: the paper's validation tests (MODEL.md section 10)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tcpa.errors import InputError
from tcpa.io.outputs import StageResult, apply_params, output_path
from tcpa.io.results import Dataset, Timer
from tcpa.physics.protocols import isobaric_work, status_counts, stored_energy
from tcpa.solver import equilibrium
from tcpa.solver.status import failures


def simulate_dma(
    scene,
    params: dict | None = None,
    out: str | Path | None = None,
    *,
    overwrite=False,
    command: str | None = None,
    inputs=None,
) -> StageResult:
    """Stress-strain at both temperatures, free stroke at the preload, blocked force at fixed
    length, and the stiffness ratio hot/cold (the paper's DMA validation)."""
    out = output_path(out, overwrite)  # refused before the work if it exists
    with Timer() as timer:
        sc = apply_params(scene, params).with_values({"boundary.axial": "force"})
        pr = sc.protocol
        temps = np.array([sc.temperatures.low, sc.temperatures.actuation])
        F = np.linspace(0.0, pr.max_force, pr.points)
        ramp = equilibrium(sc, temps[:, None], force=F[None, :], path_axis=1)
        pre = equilibrium(sc, temps, force=pr.preload)
        free_stroke = float(pre.strain[0] - pre.strain[1])  # contraction positive
        # Blocked force: hold the length of the cold preloaded state, heat to actuation.
        iso = equilibrium(
            sc.with_values({"boundary.axial": "displacement"}),
            temps,
            strain=np.where(np.isfinite(pre.strain[0]), pre.strain[0], 0.0),
        )
        blocked = float(iso.force[1] - iso.force[0])
        stiffness = []
        for row in range(2):
            ok = ramp.converged[row]
            stiffness.append(float(np.polyfit(ramp.strain[row, ok], F[ok], 1)[0]) if ok.sum() >= 2 else float("nan"))
        ratio = stiffness[1] / stiffness[0] if stiffness[0] else float("nan")
        status = "ok" if ramp.converged.all() and pre.converged.all() and iso.converged.all() else "some points failed"
        unstable = int(np.sum(ramp.converged & ~ramp.stable))
    length = sc.muscle_length
    summary = {
        "free_stroke_strain": free_stroke,
        "free_stroke_mm": free_stroke * length * 1e3,
        "blocked_force_N": blocked,
        "stiffness_cold_N": stiffness[0],
        "stiffness_hot_N": stiffness[1],
        "stiffness_ratio_hot_cold": ratio,
        "unstable_points": unstable,
        "status_counts": status_counts(ramp.status),
    }
    content = {
        "temperature": Dataset(temps, "C"),
        "force": Dataset(F, "N"),
        "stress": Dataset(F / sc.fiber_area, "Pa"),
        "strain": Dataset(ramp.strain, "-", {"dims": "temperature, force"}),
        "alpha": Dataset(ramp.alpha, "rad"),
        "tau_i": Dataset(ramp.tau_i, "rad/m"),
        "torque": Dataset(ramp.torque, "N m"),
        "stable": Dataset(ramp.stable, ""),
        "min_eigenvalue": Dataset(ramp.min_eigenvalue, "-"),
        "status": Dataset(ramp.status, ""),
        "preload_strain": Dataset(pre.strain, "-"),
        "blocked_force": Dataset(iso.force, "N"),
        **{k: v for k, v in summary.items() if not isinstance(v, dict)},
    }
    st = np.concatenate([np.ravel(ramp.status), np.ravel(pre.status), np.ravel(iso.status)])
    return StageResult(
        "simulate-dma",
        status,
        None,
        dict(params or {}),
        summary=summary,
        failures=failures(st),
        total=st.size,
        unit="equilibria",
        kind="map",
        content=content,
        provenance=dict(scene=sc, inputs=inputs, wall_time_s=timer.elapsed, command=command),
    ).saved(out, overwrite)


def simulate_isobaric(
    scene,
    params: dict | None = None,
    out: str | Path | None = None,
    *,
    loads=None,
    twists=None,
    overwrite=False,
    command: str | None = None,
    inputs=None,
) -> StageResult:
    """For each load: strain at both temperatures, actuation strain, work; and work against tau_00."""
    out = output_path(out, overwrite)  # refused before the work if it exists
    with Timer() as timer:
        sc = apply_params(scene, params)
        pr = sc.protocol
        loads = np.asarray(
            loads if loads is not None else (pr.loads or np.linspace(pr.preload, pr.max_force, pr.points)), dtype=float
        )
        twists = np.asarray(twists if twists is not None else (pr.twists or np.linspace(0.0, 200.0, 9)), dtype=float)
        for name, a in (("loads (--loads)", loads), ("twists (--twists)", twists)):
            if a.ndim != 1 or a.size == 0:
                raise InputError(f"{name}: no points given (need at least one value)")
            if not np.isfinite(a).all():
                raise InputError(f"{name} = {a.tolist()!r}: every value must be finite")
        base = isobaric_work(sc, loads)
        tw = isobaric_work(sc, loads, tau_00=twists)
        wmax = np.nanmax(np.where(np.isfinite(tw["work_per_length"]), tw["work_per_length"], -np.inf), axis=-1)
        wmax = np.where(np.isfinite(wmax), wmax, np.nan)
        energy = stored_energy(sc, tau_00=twists)
    S = sc.geometry.fiber_length
    area = sc.fiber_area
    ok = np.isfinite(base["work_per_length"])
    i = int(np.nanargmax(np.where(ok, base["work_per_length"], -np.inf))) if ok.any() else 0
    summary = {
        "loads": int(loads.size),
        "max_work_per_length_J_per_m": float(base["work_per_length"][i]) if ok.any() else float("nan"),
        "load_at_max_work_N": float(loads[i]),
        "actuation_strain_at_max": float(base["actuation_strain"][i]) if ok.any() else float("nan"),
        "max_work_J_per_kg": float(base["work_per_length"][i] / (sc.material.density * area))
        if ok.any()
        else float("nan"),
        "status_counts": status_counts(base["status"]),
    }
    content = {
        "load": Dataset(loads, "N"),
        "stress": Dataset(loads / area, "Pa"),
        "strain_low": Dataset(base["strain_low"], "-"),
        "strain_act": Dataset(base["strain_act"], "-"),
        "actuation_strain": Dataset(base["actuation_strain"], "-", {"sign": "contraction positive"}),
        "work_per_length": Dataset(base["work_per_length"], "J/m"),
        "work": Dataset(base["work_per_length"] * S, "J"),
        "stable": Dataset(base["stable"], ""),
        "status": Dataset(base["status"], ""),
        "twist": {
            "tau_00": Dataset(twists, "rad/m"),
            "work_per_length": Dataset(tw["work_per_length"], "J/m", {"dims": "tau_00, load"}),
            "max_work_per_length": Dataset(wmax, "J/m"),
            "stored_energy": Dataset(energy, "J/m"),
            "status": Dataset(tw["status"], ""),
        },
        **{k: v for k, v in summary.items() if not isinstance(v, dict)},
    }
    summary["work_vs_tau00"] = dict(zip(map(float, twists), map(float, wmax), strict=True))
    st = np.concatenate([np.ravel(base["status"]), np.ravel(tw["status"])])
    return StageResult(
        "simulate-isobaric",
        "ok" if ok.all() else "some points failed",
        None,
        dict(params or {}),
        summary=summary,
        failures=failures(st),
        total=st.size,
        unit="load points",
        kind="map",
        content=content,
        provenance=dict(scene=sc, inputs=inputs, wall_time_s=timer.elapsed, command=command),
    ).saved(out, overwrite)
