"""fit-coupling: tau_00 and the coupling constants from tensile data at both temperatures.

Objective (the paper's): the sum over the two states (temperatures) of the mean squared error of
the measured quantity (strain under force control, force under displacement control). A point
whose equilibrium fails counts with a miss of ``max|data| + range(data)`` (a penalty, reported
in the per-point status), never as a silent NaN.

Two routes:

- ``paper``: optuna, TPE sampler, Hyperband pruner, ``fit.trials`` trials (5000 in the paper).
  The low-temperature state's error is reported at step 0 so the pruner can stop a trial before
  the second state is solved. The study lives in storage beside the result (a journal file by
  default, or ``storage=`` any optuna URL), so an interrupted fit resumes where it stopped.
- ``fast``: a scrambled Sobol multistart in the bounds, then a bounded least-squares polish of
  the best starts (scipy ``least_squares``, trust-region reflective).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tcpa.errors import InputError
from tcpa.fitting.fast import fit_fast
from tcpa.fitting.objective import CaseFit, Objective
from tcpa.fitting.optuna_study import fit_paper, redact, worker_offset
from tcpa.io.data import read_tensile_csv
from tcpa.results.files import Dataset, file_sha256
from tcpa.results.stage import Row, StageResult, Summary
from tcpa.scene.cases import ALL_CASES, case_overrides
from tcpa.solver.status import failures

__all__ = ["CaseRow", "CouplingSummary", "fit_coupling", "two_state_data"]


@dataclass
class CaseRow(Row):
    """One case fitted by one route: its objective, wall time [s], optuna trials and objective
    evaluations, fitted parameters, the parameters at a bound, the fit's status and the path
    that evaluated the objective."""

    case: str
    method: str
    objective: float
    wall_time_s: float
    trials: int
    evaluations: int
    params: dict[str, float]
    at_bound: list[str]
    status: str
    evaluation_path: str


@dataclass
class CouplingSummary(Summary):
    """The best case of the fit, one row per case and route (:class:`CaseRow`), what was
    measured (strain under force control, force under displacement control) and its unit, and
    the wall time [s]."""

    best_case: str
    table: list[CaseRow]
    measured: str
    unit: str
    wall_time_s: float


def two_state_data(scene, data_path, stage: str):
    """The tensile data of a stage that needs two temperatures.

    Parameters
    ----------
    scene : Scene
        The scene the data are read for.
    data_path : str or Path
        The tensile test.
    stage : str
        The stage's name, for the message.

    Returns
    -------
    TensileData
        The data, with rows at exactly two temperatures.

    Raises
    ------
    InputError
        Data at other than two temperatures.
    DataError
        A file that cannot be read.
    """
    data = read_tensile_csv(data_path, scene)
    if len(data.states()) < 2:
        raise InputError(f"{data_path}: {stage} needs data at two temperatures (found {data.states()})")
    return data


def _fit_cases(
    scene,
    data,
    data_path,
    cases,
    method,
    trials,
    seed,
    storage,
    sampler_seed,
    workers,
    local,
    study,
    progress,
    case_workers: int = 1,
) -> dict[str, dict[str, CaseFit]]:
    """Every case by every route asked for (a second-order case's fast fit also starts from its
    first-order optimum, so it never fits worse than the case it contains). With
    ``case_workers`` > 1 the cases' optuna studies run side by side on as many worker processes,
    while this process makes the fast fits: each study is its case's alone, so its trials are
    those it makes one after another."""
    paper = method in ("paper", "compare")
    side = case_workers > 1 and paper and len(cases) > 1
    fp = {c: f"{scene.sha256()}:{file_sha256(data_path)}:{c}:{trials}" for c in cases}
    name = {c: f"{study or 'fit-coupling'}-{c}" for c in cases}
    pending: dict = {}
    ex = None
    if side:
        from tcpa.parallel.executors import local_processes

        ex = local_processes(min(case_workers, len(cases)))
        toml = scene.to_toml()
        # The studies with most free parameters (the longest) first.
        for c in sorted(cases, key=lambda c: -len(Objective(scene, data, c).names)):
            args = (toml, str(data_path), c, str(storage), name[c], sampler_seed, trials, fp[c], local)
            pending[c] = ex.submit(_paper_case, *args)
    fits: dict[str, dict[str, CaseFit]] = {}
    try:
        for c in cases:
            fits[c] = {}
            if method in ("fast", "compare"):
                nested = [fits[c[0] + "1"]["fast"].params] if c[1] == "2" and c[0] + "1" in fits else []
                fits[c]["fast"] = fit_fast(
                    Objective(scene, data, c), seed=seed, starts=scene.fit.starts, extra_starts=nested
                )
            if paper and not side:
                fits[c]["paper"] = fit_paper(
                    Objective(scene, data, c),
                    storage,
                    name[c],
                    sampler_seed,
                    trials,
                    fp[c],
                    workers=workers,
                    scene=scene,
                    data_path=data_path,
                    local=local,
                    progress=progress,
                )
        for c, fut in pending.items():
            fits[c]["paper"] = fut.result()
    except BaseException:
        if ex is not None:  # (an error or an interrupt: the other studies are stopped, not awaited)
            getattr(ex, "end", ex.close)()
        raise
    if ex is not None:
        ex.close()
    return fits


def _paper_case(scene_toml, data_path, case, storage, study_name, seed, trials, fingerprint, local) -> CaseFit:
    """One case's optuna study on a worker process (:func:`_fit_cases`)."""
    from tcpa.scene import scene_from_toml

    scene = scene_from_toml(scene_toml)
    obj = Objective(scene, read_tensile_csv(data_path, scene), case)
    return fit_paper(obj, storage, study_name, seed, trials, fingerprint, local=local)


def _case_groups(fits, unit) -> tuple[dict, list[CaseRow]]:
    """The result groups per case and route, and the summary table rows."""
    groups: dict = {}
    table: list[CaseRow] = []
    for c, per in fits.items():
        g = {}
        for m, f in per.items():
            g[m] = {
                "params": dict(f.params),
                "prediction": Dataset(f.prediction, unit),
                "status": Dataset(f.point_status, ""),
                "objective": f.objective,
                "rmse": math.sqrt(f.objective / len(f.state_mse)),
                "wall_time_s": f.wall_time_s,
                "evaluations": f.evaluations,
                "trials": f.trials,
                "pruned": f.pruned,
                "at_bound": ",".join(f.at_bound),
                "fit_status": f.status,
                "evaluation_path": f.path,
            }
            table.append(
                CaseRow(
                    c, m, f.objective, f.wall_time_s, f.trials, f.evaluations, f.params, f.at_bound, f.status, f.path
                )
            )
        best_m = min(per, key=lambda m: per[m].objective)
        g["params"] = dict(per[best_m].params)
        g["best_method"] = best_m
        groups[c] = g
    return groups, table


def _study_storage(storage, method, workers, seed, worker, local):
    """(storage, sampler seed) of the paper route: ``storage`` (in memory when none is given); on
    a shared storage every process samples with its own seed (same seed, same proposals)."""
    if storage is None and method != "fast":
        if workers > 1:
            raise InputError(
                "fit-coupling --workers > 1 needs a shared study: give a storage (the command line puts a "
                "journal file beside the result)"
            )
        storage = "memory"
    return storage, seed if local else seed + (worker if worker is not None else worker_offset())


def _check_case_workers(case_workers: int, workers: int, local: bool) -> None:
    """``case_workers`` of :func:`fit_coupling`, checked against its other settings."""
    if case_workers < 1:
        raise InputError(f"case_workers = {case_workers!r}: expected a whole number >= 1")
    if case_workers > 1 and workers > 1:
        raise InputError("case_workers > 1 and workers > 1: give one (cases side by side, or processes on one study)")
    if case_workers > 1 and not local:
        raise InputError(
            "case_workers > 1 runs each case's study in a process of its own: a shared study (storage given by "
            "the user) is joined with workers or by other processes instead"
        )


def _settings(scene, case, method, trials, seed):
    """The fit's case(s), route, budget and seed (the scene's ``[fit]`` where not given), checked."""
    case = case or scene.fit.case
    method = method or scene.fit.method
    if method not in ("paper", "fast", "compare"):
        raise InputError(f"method = {method!r}: expected paper, fast or compare")
    cases = list(ALL_CASES) if case == "all" else [case]
    for c in cases:
        case_overrides(c)
    return case, method, trials or scene.fit.trials, scene.fit.seed if seed is None else seed, cases


def _data_group(data) -> dict:
    """The tensile data as read."""
    return {
        "temperature": Dataset(data.temperature, "C"),
        "strain": Dataset(data.strain, "-"),
        "force": Dataset(data.force, "N"),
    }


def fit_coupling(
    scene,
    data_path: str | Path,
    *,
    case: str | None = None,
    method: str | None = None,
    trials: int | None = None,
    seed: int | None = None,
    storage: str | None = None,
    shared: bool | None = None,
    workers: int = 1,
    progress=None,
    study: str | None = None,
    worker: int | None = None,
    case_workers: int = 1,
) -> StageResult[CouplingSummary]:
    """Fit the coupling and the stored twist of one case, or of every case, to a tensile test.

    The paper's route runs on an optuna study named ``<study>-<case>`` (default
    ``fit-coupling-<case>``) in ``storage``: in memory by default, a journal file (the command
    line puts one beside the result), or any optuna URL (``sqlite:///f.db``,
    ``postgresql+psycopg2://user@host/db``, ``mysql+pymysql://...``). Processes on other machines
    that run the same command on the same storage join the study; together they stop at
    ``trials`` finished trials.

    Parameters
    ----------
    scene : Scene
        The coil and its DMA protocol.
    data_path : str or Path
        A tensile test at two temperatures (a tidy CSV, or a lab file the scene's ``[data]``
        table says how to read).
    case : str, optional
        ``A1`` ... ``C2``, or ``"all"`` (default ``fit.case``).
    method : str, optional
        ``fast`` (bounded least squares from several starts), ``paper`` (the paper's optuna
        protocol) or ``compare`` (both); default ``fit.method``.
    trials : int, optional
        Finished trials of the paper's route (default ``fit.trials``).
    seed : int, optional
        Seed of the starts and the sampler (default ``fit.seed``).
    storage : str, optional
        The optuna storage of the paper's route (default: in memory).
    shared : bool, optional
        The storage is shared with other processes (default: a storage was given).
    workers : int
        Processes of the paper's route on this machine.
    progress : Progress, optional
        An optuna callback, advanced per trial.
    study : str, optional
        The study's name prefix (default ``fit-coupling``).
    worker : int, optional
        This process's index among those sharing a study: it seeds this process's sampler
        (default: from the host name and process id).
    case_workers : int
        Worker processes that run the cases' studies of the paper's route side by side (each
        case's study in one process; the fits are those made one after another). Not with
        ``workers`` > 1, nor with a study shared with other processes.

    Returns
    -------
    StageResult[CouplingSummary]
        The best case's parameters in ``params``, every case's fit and RMSE in ``summary`` and
        the result's ``cases`` group; the first line names parameters at their bounds.

    Raises
    ------
    InputError
        An unknown case or method, or data at fewer than two temperatures.
    DataError
        A data file that cannot be read (file, line and column named).
    StorageUnavailable
        A shared study's storage that stopped answering and did not come back in time.
    """
    t_start = time.perf_counter()
    case, method, trials, seed, cases = _settings(scene, case, method, trials, seed)
    data = two_state_data(scene, data_path, "fit-coupling")
    local = storage is None if shared is None else not shared
    _check_case_workers(case_workers, workers, local)
    storage, sampler_seed = _study_storage(storage, method, workers, seed, worker, local)
    route = (method, trials, seed, storage, sampler_seed, workers, local, study, progress, case_workers)
    fits = _fit_cases(scene, data, data_path, cases, *route)
    chosen = {c: min(f.values(), key=lambda x: x.objective) for c, f in fits.items()}
    best_case = min(chosen, key=lambda c: chosen[c].objective)
    best = chosen[best_case]
    unit = "-" if data.measured == "strain" else "N"
    groups, table = _case_groups(fits, unit)
    content: dict = {
        "data": _data_group(data),
        "measured": data.measured,
        "best_case": best_case,
        "storage": redact(str(storage)) if storage is not None else "",
        "sampler_seed": sampler_seed,
        "cases": groups,
        "params": dict(best.params),
        "prediction": Dataset(best.prediction, unit),
        "status": Dataset(best.point_status, ""),
    }
    rmse = math.sqrt(float(np.mean((np.where(np.isfinite(best.prediction), best.prediction, 0) - data.values) ** 2)))
    wall = time.perf_counter() - t_start
    params = dict(best.params)
    params.update(case_overrides(best_case))
    summary = CouplingSummary(best_case, table, data.measured, unit, wall)
    bad = {f"data points of the best fit ({best_case}) {k}": v for k, v in failures(best.point_status).items()}
    return StageResult(
        "fit-coupling",
        best.status,
        summary,
        params,
        best.prediction,
        rmse,
        failures=bad,
        total=int(np.size(best.point_status)),
        unit="data points",
        caveat=f"best fit ({best_case}) has {', '.join(best.at_bound)} at its bound: a finding (or widen [fit] free)"
        if best.at_bound
        else "",
        content=content,
        provenance=dict(
            scene=scene,
            inputs={"tensile": data_path},
            seed=seed,
            wall_time_s=wall,
            readings={"tensile": data.reading} if data.reading else None,
            attrs={"rmse": rmse, "rmse_units": unit, "method": method, "case": case},
        ),
    )
