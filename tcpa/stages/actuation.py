"""simulate-actuation: the muscle heated in time, quasi-statically, open or closed loop.

The heat input, the lumped thermal model and the load's equilibrium at every step are those of
:mod:`tcpa.thermal` (``response`` for the open loop, ``control`` for the PID, ``loads`` for what
the muscle works against). Reported: the time series with each step's status; for a step input
the time constant, rise time, steady change and recovery of temperature and of what the load
records; for a periodic input the work and electrical energy of the last cycle; optionally a
sine sweep and its -3 dB bandwidth.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tcpa.errors import InputError
from tcpa.results.files import Dataset
from tcpa.results.stage import StageResult, Summary
from tcpa.solver import Status
from tcpa.solver.status import failures
from tcpa.thermal.control import control
from tcpa.thermal.loads import Load, resolve
from tcpa.thermal.lumped import length_of, lumped_for, surface_area
from tcpa.thermal.response import cycle_energetics, frequency_response, run, step_metrics

__all__ = ["ActuationSummary", "simulate_actuation"]


@dataclass
class ActuationSummary(Summary):
    """The lumped thermal model of the run (time constant [s], heat capacity [J/K], loss
    conductance [W/K], resistance [ohm], the heat-transfer coefficient [W/(m^2 K)] and where it
    comes from), the load, the failed steps and the wall time [s]; ``metrics``: what the input
    gives (a step's time constants, rise times, steady changes and recoveries of the temperature
    and of what the load records; a periodic input's work and electrical energy; a closed loop's
    error and guard; a sine sweep's bandwidth), by name with the unit in it."""

    thermal_time_constant_s: float
    heat_capacity_J_per_K: float
    loss_conductance_W_per_K: float
    resistance_ohm: float
    h_W_per_m2K: float
    load: str
    h_source: str
    failed_steps: int = 0
    wall_time_s: float = 0.0
    metrics: dict[str, Any] = field(default_factory=dict)

    def scalars(self) -> dict[str, Any]:
        out = {k: v for k, v in super().scalars().items()}
        out.update({k: v for k, v in self.metrics.items() if isinstance(v, (int, float, str, np.generic))})
        return out


_UNITS = {
    "time": "s",
    "target": "-",
    "measured": "-",
    "temperature": "C",
    "temperature_eff": "C",
    "power": "W",
    "current": "A",
    "status": "",
    "strain": "-",
    "force": "N",
    "stable": "",
}


def _cycle_starts(a, res: dict, key: str, content: dict, summary: ActuationSummary) -> None:
    """A periodic input's cycles: what the load records at the start of each (``cycle_start_*``)
    and its mean change per cycle from the second cycle on, when the thermal cycle repeats
    (``*_drift_per_cycle``: a muscle that ratchets, with the stored twist relaxing; the first
    cycle starts from the cold rest, so its change is not drift)."""
    t = res["time"]
    starts = a.t_on + a.period * np.arange(int(max(0.0, (t[-1] - a.t_on)) // a.period) + 1)
    values = np.interp(starts, t, res[key])
    content[f"cycle_start_{key}"] = Dataset(values, _UNITS[key])
    content["cycle_start_time"] = Dataset(starts, "s")
    if values.size >= 3:
        summary.metrics[f"{key}_drift_per_cycle"] = float(np.mean(np.diff(values[1:])))


def _open_loop(scene, load: Load, summary: ActuationSummary) -> tuple[dict, dict]:
    a = scene.actuation
    res = run(scene, load=load)
    key = load.recorded
    content: dict[str, Any] = {
        k: Dataset(res[k], a.input if k == "input" else _UNITS[k])
        for k in ("time", "input", "temperature", "temperature_eff", "power", "strain", "force", "status", "stable")
    }
    if "twist" in res:
        content["twist"] = Dataset(res["twist"], "rad/m")
    for name, values in res.get("rest_state", {}).items():  # the states carried in time (section 16)
        content[f"state_{name}"] = Dataset(values, "rad/m")
        summary.metrics[f"state_{name}_change_rad_per_m"] = float(values[-1] - values[0])
        summary.metrics["state_sweeps"] = int(res["state_sweeps"])
    if a.profile == "step":
        undefined = []
        for name in ("temperature", key):
            for k, v in step_metrics(res["time"], res[name], a.t_on, a.t_off).items():
                if np.isfinite(v):
                    summary.metrics[f"{name}_{k}"] = v
                else:
                    undefined.append(f"{name}_{k}")
        if undefined:  # said, not left as NaN: a recovery needs an off phase, a time a crossing
            why = "the input never turns off" if a.t_off is None else "not reached within the run"
            summary.metrics["metrics_not_defined"] = f"{', '.join(undefined)} ({why})"
    if a.profile in ("square", "sine"):
        _cycle_starts(a, res, key, content, summary)
    summary.metrics.update(cycle_energetics(scene, res, load))
    summary.metrics["electrical_energy_J"] = float(np.sum(res["power"][:-1] * np.diff(res["time"])))
    summary.failed_steps = int(np.sum(~np.isin(res["status"], [Status.CONVERGED, Status.FOLD])))
    return res, content


def simulate_actuation(
    scene, *, frequencies=None, control_args: dict | None = None, load: Load | None = None
) -> StageResult[ActuationSummary]:
    """The time response of the muscle, open loop or closed loop, step by step.

    Parameters
    ----------
    scene : Scene
        A coiled muscle with its ``[actuation]`` table (input, heat loss, duration, steps).
    frequencies : array, optional
        Frequencies [Hz] of a frequency sweep of the input (default: none).
    control_args : dict, optional
    XX
        arguments); default open loop.
    load : Load, optional
        The load the muscle works against (default: the one ``actuation.load`` names).

    Returns
    -------
    StageResult[ActuationSummary]
        Per step: time, input, temperatures, power, strain, force, status and stability; the
        thermal time constant and the steady changes in ``summary``. Steps past the material's
        range carry status 8 and make the result partial (its first line FAILED).

    Raises
    ------
    InputError
        A scene without ``[geometry]``, or an unknown load.
    """
    if scene.geometry is None:
        raise InputError("simulate-actuation needs a coiled muscle: the scene has no [geometry] table")
    load = resolve(scene, load)
    a = scene.actuation
    t0 = time.perf_counter()
    lump = lumped_for(scene)
    summary = ActuationSummary(
        thermal_time_constant_s=lump.tau,
        heat_capacity_J_per_K=lump.C_th,
        loss_conductance_W_per_K=lump.G,
        resistance_ohm=lump.R_0,
        h_W_per_m2K=lump.G / surface_area(scene),
        load=load.name,
        h_source=(
            "given"
            if a.h is not None and a.convection != "natural"
            else (
                f"natural convection at every step's temperature (x {a.h_scale:g})"
                if a.convection == "natural"
                else "natural convection (Churchill-Chu)"
            )
            + f" at a length of {length_of(scene) * 1e3:.3g} mm ({a.convection_length})"
        )
        + (f", radiation (emissivity {a.emissivity:g})" if a.emissivity > 0 else ""),
    )
    if control_args:
        res = control(scene, load=load, **control_args)
        content: dict[str, Any] = {
            k: Dataset(res[k], _UNITS[k])
            for k in ("time", "target", "measured", "temperature", "temperature_eff", "power", "current", "status")
        }
        summary.metrics.update(
            rms_error=res["rms_error"],
            guard_steps=res["guard_steps"],
            max_temperature_C=res["max_temperature_C"],
            controlled=res["on"],
            control_method=res["method"],
            control_passes=res["passes"],
        )
    else:
        res, content = _open_loop(scene, load, summary)
    if frequencies is not None:
        fr = frequency_response(scene, frequencies, load=load)
        content["frequency_response"] = {
            "frequency": Dataset(fr["frequency_Hz"], "Hz"),
            "amplitude": Dataset(fr["amplitude"], _UNITS[fr["recorded"]]),
        }
        summary.metrics["bandwidth_3dB_Hz"] = fr["bandwidth_3dB_Hz"]
    summary.wall_time_s = time.perf_counter() - t0
    content.update({k: v for k, v in summary.scalars().items() if isinstance(v, (int, float, str))})
    bad = failures(res["status"])
    return StageResult(
        "simulate-actuation",
        "ok" if not bad else "some steps failed",
        summary,
        arrays=res,
        failures=bad,
        total=int(np.size(res["status"])),
        unit="steps",
        warnings=list(res.get("warnings", [])),
        content=content,
        provenance=dict(scene=scene, wall_time_s=summary.wall_time_s),
    )
