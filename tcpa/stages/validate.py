"""validate: every shipped real dataset, under each reading and each actuation mechanism.

The readings, mechanisms, physical bounds and scores are those of :mod:`tcpa.validation`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tcpa.errors import InputError, SceneError
from tcpa.io.data import read_tensile_csv
from tcpa.parallel.executors import here_and_processes, processes
from tcpa.results.files import Dataset
from tcpa.results.stage import Row, StageResult, Summary
from tcpa.validation import MECHANISMS, READINGS, RealDataset, ValidationFit, fit_one, shipped_datasets, table, verdict
from tcpa.validation.apriori import APrioriRung, SingleFit, a_priori, apriori_rung, single_fits, with_gap_closed

__all__ = ["ValidateSummary", "apriori_table", "bound_caveat", "table", "validate"]


@dataclass
class ValidateSummary(Summary):
    """Every fit (one per dataset, reading and mechanism), the verdict per dataset and reading
    (which mechanism the data support, by AIC), and the wall time [s]."""

    fits: list[ValidationFit]
    verdicts: dict[str, dict[str, str]]
    wall_time_s: float
    #: Per dataset, the a priori rung (:class:`~tcpa.validation.apriori.APrioriRung`): nothing
    #: fitted, slack only, the direct fit, the floor; for the dataset the a priori misses most,
    #: the single parameters freed from it. Datasets without a datasheet are in ``notes``.
    apriori: list[APrioriRung] | None = None
    notes: list[str] | None = None


@dataclass
class APrioriTableRow(Row):
    """One dataset's a priori rung: the RMSEs [N] nothing fitted, slack only, the direct fit and
    the data's floor, the a priori over the direct fit, the same with the annealed stored twist,
    and the bonded ply's a priori RMSE ("-" for a monocoil)."""

    dataset: str
    a_priori_N: float
    slack_only_N: float
    direct_fit_N: float
    floor_N: float
    a_priori_over_direct: float
    annealed_a_priori_N: float
    annealed_over_direct: float
    ply_bonded_a_priori_N: float | str


def apriori_table(rungs: list[APrioriRung]) -> list[APrioriTableRow]:
    """One row per dataset: the four RMSEs side by side [N] and the a priori over the direct fit.

    Parameters
    ----------
    rungs : list of APrioriRung
        The a priori rungs of :func:`validate`.

    Returns
    -------
    list of APrioriTableRow
        The table's rows.

    Raises
    ------
    None
        It only reads the rungs.
    """
    return [
        APrioriTableRow(
            r.dataset,
            r.apriori_N,
            r.slack_only_N,
            r.direct_N,
            r.floor_N,
            r.ratio,
            r.annealed_N,
            r.annealed_ratio,
            r.bonded_N if r.bonded_N is not None else "-",
        )
        for r in rungs
    ]


def _apriori_task(ds, data) -> tuple[APrioriRung | None, list[SingleFit], str]:
    """A dataset's a priori rung and its single-parameter fits, before any direct fit (a worker
    process's task; the rung's direct fit is set when it is known): (rung or None, fits, why
    there is none)."""
    try:
        rung = apriori_rung(ds.name, ds.scene, data, math.nan)
    except SceneError as e:
        return None, [], f"{ds.name}: no a priori prediction ({e})"
    return rung, single_fits(a_priori(ds.scene).scene, data), ""


def _rungs(chosen, aprioris, rows) -> tuple[list[APrioriRung], list[str]]:
    """The a priori rung of every dataset whose specimen has a datasheet, against its best
    direct fit; the single parameters freed for the one it misses most."""
    rungs, notes, singles = [], [], {}
    for ds, (rung, fits_1, why) in zip(chosen, aprioris, strict=True):
        fits = [r.rmse_N for r in rows if r.dataset == ds.name and r.failed_points == 0]
        if not fits:
            continue
        if rung is None:
            notes.append(why)
            continue
        rung.direct_N = min(fits)
        rungs.append(rung)
        singles[ds.name] = fits_1
    if rungs:
        worst = max(rungs, key=lambda r: r.ratio)
        worst.singles = with_gap_closed(singles[worst.dataset], worst)
    return rungs, notes


def _rung_group(r: APrioriRung) -> dict:
    return {
        "prediction": Dataset(r.prediction, "N"),
        "status": Dataset(r.status, ""),
        "a_priori_N": r.apriori_N,
        "slack_only_N": r.slack_only_N,
        "direct_fit_N": r.direct_N,
        "floor_N": r.floor_N,
        "ratio": r.ratio,
        "ply_bonded_a_priori_N": r.bonded_N if r.bonded_N is not None else float("nan"),
        "values": {row["quantity"]: row["value"] for row in r.rows},
        "sources": {row["quantity"]: row["from"] for row in r.rows},
        "notes": "; ".join(r.notes),
        **({"singles": {x["parameter"]: x["rmse_N"] for x in r.singles}} if r.singles else {}),
    }


def bound_caveat(fits: list[ValidationFit]) -> str:
    """Fits with a parameter at its bound, said: a finding about the data or the model.

    Parameters
    ----------
    fits : list of ValidationFit
        The fits of :func:`validate`.

    Returns
    -------
    str
        The finding for the first line ("" when no fit is at a bound).

    Raises
    ------
    None
        It only reads the fits.
    """
    n = sum(1 for r in fits if r.at_bound)
    return (
        f"{n} of {len(fits)} fits have a parameter at its bound (see at_bound): a finding, not a success" if n else ""
    )


def _fit_task(ds, measured, mech, reading, starts, seed) -> ValidationFit:
    """One fit of :func:`validate` (a worker process's task)."""
    return fit_one(ds, ds.scene, measured, mech, reading, starts=starts, seed=seed)


def _fit_group(r: ValidationFit) -> dict:
    """One fit's group of the result file."""
    return {
        "prediction": Dataset(r.prediction, "N"),
        "status": Dataset(r.status, ""),
        "params": {**r.values, **r.slopes},
        "at_bound": ",".join(r.at_bound),
        **{
            k: getattr(r, k)
            for k in ("rmse_N", "heldout_rmse_N", "floor_N", "tau_00_source", "aic", "bic", "n", "k", "evaluation_path")
        },
        **{f"rmse_N_at_{t}C": v for t, v in r.rmse_per_T.items()},
    }


def _chosen_datasets(datasets, scene, data, data_dir) -> list[RealDataset]:
    if (scene is None) != (data is None):
        raise InputError("validate SCENE --data CSV: give both the scene of the specimen and its data")
    if scene is not None and data is not None:
        return [RealDataset(Path(data).stem, Path(data), scene)]
    shipped = shipped_datasets(data_dir, every=datasets is not None)
    chosen = [d for d in shipped if datasets is None or d.name in datasets]
    if not chosen:
        raise InputError(f"datasets = {datasets!r}: none of {', '.join(d.name for d in shipped)}")
    return chosen


def _fit_all(chosen, measured_by, readings, mechanisms, starts, seed, workers, progress) -> tuple[list, list]:
    """Every dataset x reading x mechanism fitted, on ``workers`` processes, in that order, and
    beside them each dataset's a priori rung (:func:`_apriori_task`)."""
    tasks = [(ds, reading, mech) for ds in chosen for reading in readings for mech in mechanisms]
    n = max(1, min(int(workers), len(tasks)))
    if progress is not None:
        rungs = f"{len(chosen)} a priori rung{'s' if len(chosen) != 1 else ''}"
        progress(f"validate: {len(tasks)} fits and {rungs} on {processes(n)}")
    rows = []
    with here_and_processes(n) as ex:
        futures = [
            ex.submit(_fit_task, ds, measured_by[ds.name], mech, reading, starts, seed) for ds, reading, mech in tasks
        ]
        rung_futures = [ex.submit(_apriori_task, ds, measured_by[ds.name]) for ds in chosen]
        for (ds, reading, mech), fut in zip(tasks, futures, strict=True):
            rows.append(fut.result())
            if progress is not None:
                progress(f"{ds.name} {reading} {mech}: RMSE {rows[-1].rmse_N:.4g} N")
        aprioris = [f.result() for f in rung_futures]
    return rows, aprioris


def validate(
    *,
    datasets=None,
    scene=None,
    data: str | Path | None = None,
    mechanisms=MECHANISMS,
    readings=READINGS,
    starts: int = 32,
    seed: int = 0,
    data_dir: Path | None = None,
    progress=None,
    workers: int = 1,
) -> StageResult[ValidateSummary]:
    """Fit the REAL datasets under each reading and mechanism, with bounds from the specimen.

    Parameters
    ----------
    datasets : sequence of str, optional
        The shipped datasets to fit by name (default all).
    scene : Scene, optional
        A lab's own specimen (its ``[specimen]`` table gives the bounds), with ``data``.
    data : str or Path, optional
        The specimen's isometric or isobaric tensile test, with ``scene``.
    mechanisms : sequence of str
        Among ``microstructure``, ``untwist`` and ``both``.
    readings : sequence of str
        Among ``normal`` and ``material`` (the two bending frames).
    starts : int
        Multistart points per fit.
    seed : int
        Seed of the starts.
    data_dir : Path, optional
        The folder of the shipped datasets' data (default: the copies shipped with tcpa).
    progress : callable, optional
        Called with one line of text per finished fit.
    workers : int
        Processes for the independent fits (each fit is the same on any number).

    Returns
    -------
    StageResult[ValidateSummary]
        One result: per dataset, reading and mechanism the RMSE against the data's floor,
        held-out RMSE, AIC/BIC and the parameters at a bound; per dataset the a priori rung. Its
        first line says "done" with the findings (fits at a bound, the a priori ratio).

    Raises
    ------
    InputError
        ``scene`` without ``data`` (or the reverse), or no shipped dataset of the names given.
    DataError
        A data file that cannot be read.
    """
    chosen = _chosen_datasets(datasets, scene, data, data_dir)
    t0 = time.perf_counter()
    rows: list[ValidationFit] = []
    content: dict[str, Any] = {}
    inputs: dict[str, Path] = {}
    how_read: dict[str, Any] = {}
    measured_by = {}
    for ds in chosen:
        measured = read_tensile_csv(ds.data_path, ds.scene)
        measured_by[ds.name] = measured
        inputs[ds.name] = ds.data_path
        if measured.reading:
            how_read[ds.name] = measured.reading
        g: dict[str, Any] = {
            "data": {
                "temperature": Dataset(measured.temperature, "C"),
                "strain": Dataset(measured.strain, "-"),
                "force": Dataset(measured.force, "N"),
            }
        }
        content[ds.name] = g
    fitted, aprioris = _fit_all(chosen, measured_by, readings, mechanisms, starts, seed, workers, progress)
    rows += fitted
    for r in rows:
        content[r.dataset][f"{r.reading}/{r.mechanism}"] = _fit_group(r)
    for ds in chosen:
        v = verdict([r for r in rows if r.dataset == ds.name])
        content[ds.name]["verdict"] = {k: s for k, s in v.items()}
    rungs, notes = _rungs(chosen, aprioris, rows)
    for rung in rungs:
        content[rung.dataset]["apriori"] = _rung_group(rung)
    verdicts = {d.name: verdict([r for r in rows if r.dataset == d.name]) for d in chosen}
    status = "ok" if all(r.failed_points == 0 for r in rows) else "some fits have failed points"
    bad = {
        f"points without equilibrium in the fit of {r.dataset}, {r.reading} reading, {r.mechanism}": r.failed_points
        for r in rows
        if r.failed_points
    }
    return StageResult(
        "validate",
        status,
        ValidateSummary(rows, verdicts, time.perf_counter() - t0, rungs, notes),
        failures=bad,
        total=sum(r.n for r in rows),
        unit="fitted data points",
        caveat=bound_caveat(rows),
        facts="; ".join(
            f"{r.dataset} a priori {r.ratio:.3g}x the direct fit ({r.annealed_ratio:.3g}x with the annealed twist)"
            for r in rungs
        ),
        content=content,
        provenance=dict(
            inputs=inputs,
            wall_time_s=time.perf_counter() - t0,
            seed=seed,
            scene=chosen[0].scene if len(chosen) == 1 else None,
            readings=how_read or None,
        ),
    )
