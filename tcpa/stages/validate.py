"""validate: every shipped real dataset, under each reading and each actuation mechanism.

The readings, mechanisms, physical bounds and scores are those of :mod:`tcpa.validation.fits`.
"""

from __future__ import annotations

import time
from pathlib import Path

from tcpa.errors import InputError
from tcpa.io.data import read_tensile_csv
from tcpa.io.outputs import StageResult, output_path
from tcpa.io.results import Dataset
from tcpa.validation.fits import MECHANISMS, READINGS, RealDataset, fit_one, shipped_datasets, table, verdict

__all__ = ["validate", "table"]


def _bound_caveat(rows) -> str:
    """Fits with a parameter at its bound, said: a finding about the data or the model."""
    n = sum(1 for r in rows if r["at_bound"])
    return (
        f"{n} of {len(rows)} fits have a parameter at its bound (see at_bound): a finding, not a success" if n else ""
    )


def _fit_group(r: dict) -> dict:
    """One fit's group of the result file."""
    return {
        "prediction": Dataset(r["prediction"], "N"),
        "status": Dataset(r["status"], ""),
        "params": {**{p["name"]: p["value"] for p in r["params"]}, **r["slopes"]},
        "at_bound": ",".join(r["at_bound"]),
        **{k: r[k] for k in ("rmse_N", "heldout_rmse_N", "floor_N", "tau_00_source", "aic", "bic", "n", "k")},
        **{f"rmse_N_at_{t}C": v for t, v in r["rmse_per_T"].items()},
    }


def validate(
    out: str | Path | None = None,
    *,
    datasets=None,
    scene=None,
    data: str | Path | None = None,
    mechanisms=MECHANISMS,
    readings=READINGS,
    starts: int = 32,
    seed: int = 0,
    overwrite: bool = False,
    command: str | None = None,
    data_dir: Path | None = None,
    progress=None,
) -> StageResult:
    """Fit every shipped real dataset (or those named in ``datasets``), or the user's ``data``
    with its ``scene``, under each reading and mechanism; one result."""
    out = output_path(out, overwrite)
    if (scene is None) != (data is None):
        raise InputError("validate SCENE --data CSV: give both the scene of the specimen and its data")
    if scene is not None:
        chosen = [RealDataset(Path(data).stem, Path(data), scene)]
    else:
        shipped = shipped_datasets(data_dir, every=datasets is not None)
        chosen = [d for d in shipped if datasets is None or d.name in datasets]
        if not chosen:
            raise InputError(f"datasets = {datasets!r}: none of {', '.join(d.name for d in shipped)}")
    t0 = time.perf_counter()
    rows, content, inputs = [], {}, {}
    for ds in chosen:
        scene = ds.scene
        data = read_tensile_csv(ds.data_path, scene)
        inputs[ds.name] = ds.data_path
        g = {
            "data": {
                "temperature": Dataset(data.temperature, "C"),
                "strain": Dataset(data.strain, "-"),
                "force": Dataset(data.force, "N"),
            }
        }
        for reading in readings:
            for mech in mechanisms:
                r = fit_one(ds, scene, data, mech, reading, starts=starts, seed=seed)
                rows.append(r)
                g[f"{reading}/{mech}"] = _fit_group(r)
                if progress is not None:
                    progress(f"{ds.name} {reading} {mech}: RMSE {r['rmse_N']:.4g} N")
        v = verdict([r for r in rows if r["dataset"] == ds.name])
        g["verdict"] = {k: s for k, s in v.items()}
        content[ds.name] = g
    verdicts = {d.name: verdict([r for r in rows if r["dataset"] == d.name]) for d in chosen}
    status = "ok" if all(r["failed_points"] == 0 for r in rows) else "some fits have failed points"
    bad = {
        f"points without equilibrium in the fit of {r['dataset']}, {r['reading']} reading, {r['mechanism']}": r[
            "failed_points"
        ]
        for r in rows
        if r["failed_points"]
    }
    return StageResult(
        "validate",
        status,
        None,
        summary={"rows": rows, "verdicts": verdicts, "wall_time_s": time.perf_counter() - t0},
        failures=bad,
        total=sum(r["n"] for r in rows),
        unit="fitted data points",
        caveat=_bound_caveat(rows),
        content=content,
        provenance=dict(
            inputs=inputs,
            wall_time_s=time.perf_counter() - t0,
            command=command,
            seed=seed,
            scene=scene if len(chosen) == 1 else None,
        ),
    ).saved(out, overwrite)
