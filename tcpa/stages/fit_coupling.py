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
import multiprocessing as mp
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

from ..data import TensileData, read_tensile_csv
from ..results import Dataset, write_result
from ..solver import Status, equilibrium
from ..cases import ALL_CASES, case_overrides  # noqa: F401  (re-exported)
from .common import StageResult, output_path

DEFAULT_BOUNDS = {
    "geometry.initial_internal_twist": (0.0, 500.0),
    "coupling.B_C1": (-1e-3, 1e-3),
    "coupling.B_C2": (-1e-6, 1e-6),
    "coupling.tau_i2": (-500.0, 500.0),
}


def free_parameters(scene, case: str) -> dict[str, tuple[float, float]]:
    """Dotted names and bounds fitted for ``case``: the case's own plus the scene's ``fit.free``."""
    names = ["geometry.initial_internal_twist"]
    # Under the material-frame reading the internal twist is locked at tau_00, so the
    # first-order coupling term vanishes identically: B_C1 is not a parameter there.
    if case[1] in "12" and scene.model.bending_frame != "material":
        names.append("coupling.B_C1")
    if case[1] == "2":
        names += ["coupling.B_C2", "coupling.tau_i2"]
    free = {n: tuple(scene.fit.free.get(n, DEFAULT_BOUNDS[n])) for n in names}
    for n, b in scene.fit.free.items():
        if n not in free and not (n in DEFAULT_BOUNDS and n not in names):
            free[n] = tuple(b)
    if scene.model.bending_frame == "material":
        free.pop("coupling.B_C1", None)
    return free


class Objective:
    """The fit objective for one case, with its per-state parts and residual vector."""

    def __init__(self, scene, data: TensileData, case: str):
        self.base = scene.with_values(case_overrides(case))
        self.data = data
        self.case = case
        self.free = free_parameters(scene, case)
        self.names = list(self.free)
        self.lo = np.array([b[0] for b in self.free.values()])
        self.hi = np.array([b[1] for b in self.free.values()])
        self.states = data.states()
        self.rows = [np.flatnonzero(data.temperature == t) for t in self.states]
        v = data.values
        self.penalty = float(np.max(np.abs(v)) + np.ptp(v) + 1e-12)
        self.evaluations = 0

    # Coupling constants span orders of magnitude around zero with either sign: the fast route
    # searches them on an asinh scale (resolution near zero), the rest linearly.
    _ASINH = ("coupling.B_C1", "coupling.B_C2")

    def _scale(self, j):
        return 1e-3 * max(abs(self.lo[j]), abs(self.hi[j]))

    def params(self, u: np.ndarray) -> dict[str, float]:
        u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
        out = {}
        for j, n in enumerate(self.names):
            if n in self._ASINH:
                c = self._scale(j)
                a, b = np.arcsinh(self.lo[j] / c), np.arcsinh(self.hi[j] / c)
                out[n] = float(np.clip(c * np.sinh(a + u[j] * (b - a)), self.lo[j], self.hi[j]))
            else:
                out[n] = float(self.lo[j] + u[j] * (self.hi[j] - self.lo[j]))
        return out

    def unit(self, params: dict[str, float]) -> np.ndarray:
        """Inverse of :meth:`params` (missing names at zero, clipped to the bounds)."""
        u = np.empty(len(self.names))
        for j, n in enumerate(self.names):
            x = min(max(params.get(n, 0.0), self.lo[j]), self.hi[j])
            if n in self._ASINH:
                c = self._scale(j)
                a, b = np.arcsinh(self.lo[j] / c), np.arcsinh(self.hi[j] / c)
                u[j] = (np.arcsinh(x / c) - a) / (b - a)
            else:
                u[j] = (x - self.lo[j]) / (self.hi[j] - self.lo[j])
        return np.clip(u, 0.0, 1.0)

    def predict(self, params: dict[str, float], states=None):
        """Predicted measured quantity and status per row (NaN where the point failed)."""
        self.evaluations += 1
        try:
            sc = self.base.with_values(params)
        except Exception:
            n = self.data.temperature.size
            return np.full(n, np.nan), np.full(n, Status.NO_CONVERGENCE, dtype=np.int8)
        d = self.data
        pred = np.full(d.temperature.size, np.nan)
        status = np.full(d.temperature.size, Status.NO_CONVERGENCE, dtype=np.int8)
        for i in (range(len(self.states)) if states is None else states):
            rows = self.rows[i]
            T = d.temperature[rows]
            if d.measured == "strain":
                r = equilibrium(sc, T, force=d.force[rows])
                out = r.strain
            else:
                r = equilibrium(sc, T, strain=d.strain[rows])
                out = r.force
            pred[rows] = np.where(r.converged, out, np.nan)
            status[rows] = r.status
        return pred, status

    def state_errors(self, params, states=None) -> list[float]:
        pred, _ = self.predict(params, states)
        v = self.data.values
        out = []
        for i in (range(len(self.states)) if states is None else states):
            rows = self.rows[i]
            miss = np.where(np.isfinite(pred[rows]), pred[rows] - v[rows], self.penalty)
            out.append(float(np.mean(miss**2)))
        return out

    def value(self, params) -> float:
        return float(sum(self.state_errors(params)))

    def residuals(self, u: np.ndarray) -> np.ndarray:
        """Residuals whose squared sum is the objective: (pred - data)/sqrt(n_state)."""
        pred, _ = self.predict(self.params(u))
        v = self.data.values
        miss = np.where(np.isfinite(pred), pred - v, self.penalty)
        w = np.empty_like(v)
        for rows in self.rows:
            w[rows] = 1.0 / math.sqrt(rows.size)
        return miss * w


@dataclass
class CaseFit:
    case: str
    method: str
    params: dict[str, float]
    objective: float
    state_mse: list[float]
    prediction: np.ndarray
    point_status: np.ndarray
    wall_time_s: float
    evaluations: int
    trials: int = 0
    pruned: int = 0
    at_bound: list[str] = field(default_factory=list)
    status: str = "converged"


def _finish(obj: Objective, method, params, t0, trials=0, pruned=0, status="converged") -> CaseFit:
    pred, st = obj.predict(params)
    errs = obj.state_errors(params)
    at_bound = [n for n, v in params.items()
                if min(abs(v - obj.free[n][0]), abs(v - obj.free[n][1])) < 1e-3 * (obj.free[n][1] - obj.free[n][0])]
    if not np.all((st == Status.CONVERGED) | (st == Status.FOLD)):
        status = f"{int(np.sum((st != Status.CONVERGED) & (st != Status.FOLD)))} data points without equilibrium"
    return CaseFit(obj.case, method, params, float(sum(errs)), errs, pred, st, time.perf_counter() - t0,
                   obj.evaluations, trials, pruned, at_bound, status)


def fit_fast(obj: Objective, seed: int = 0, starts: int = 24, polish: int = 3,
             extra_starts: list[dict[str, float]] | None = None) -> CaseFit:
    """Sobol multistart, then bounded least squares from the best ``polish`` starts.

    ``extra_starts`` (parameter dicts, e.g. the first-order case's optimum with the
    second-order constants at zero) join the multistart, so a case never fits worse than a
    case it contains.
    """
    t0 = time.perf_counter()
    k = len(obj.names)
    m = int(2 ** math.ceil(math.log2(max(starts, 2))))
    U = qmc.Sobol(d=k, scramble=True, seed=seed).random(m)
    for ps in extra_starts or []:
        U = np.vstack([obj.unit(ps), U])
    vals = np.array([obj.value(obj.params(u)) for u in U])
    best = None
    for i in np.argsort(vals, kind="stable")[:polish]:
        sol = least_squares(obj.residuals, U[i], bounds=(0.0, 1.0), method="trf", x_scale=1.0,
                            diff_step=1e-7, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
        f = float(np.sum(sol.fun**2))
        if best is None or f < best[0]:
            best = (f, sol.x)
    return _finish(obj, "fast", obj.params(best[1]), t0)


# --- the paper's protocol: optuna TPE + Hyperband -----------------------------------------

def _optuna():
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def storage_for(url_or_path: str | Path):
    """An optuna storage: a URL (``sqlite:///...``, ``postgresql://...``) or a journal file path."""
    optuna = _optuna()
    if not isinstance(url_or_path, (str, Path)):
        return url_or_path  # already an optuna storage object
    s = str(url_or_path)
    if s.startswith("journal://"):
        return storage_for(s[len("journal://"):])
    if "://" in s:
        # Processes that start together race to create the schema of a new database: retry.
        import warnings

        with warnings.catch_warnings():  # the heartbeat is marked experimental in optuna
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            return _retry(lambda: optuna.storages.RDBStorage(s, heartbeat_interval=60, grace_period=180))
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    return JournalStorage(JournalFileBackend(s))


def _retry(fn, attempts: int = 8):
    """``fn()``, retried with a random backoff while the database reports a conflict."""
    import random

    from sqlalchemy.exc import SQLAlchemyError

    for k in range(attempts):
        try:
            return fn()
        except SQLAlchemyError:
            if k == attempts - 1:
                raise
            time.sleep(random.uniform(0.05, 0.2) * (k + 1))


def worker_offset() -> int:
    """A seed offset of this process, from its host name and process id."""
    import hashlib
    import os
    import socket

    return int(hashlib.sha256(f"{socket.gethostname()}:{os.getpid()}".encode()).hexdigest()[:7], 16)


def _redact(url: str) -> str:
    """A storage URL without its password (it goes into result files)."""
    import re

    return re.sub(r"(://[^:/@]+):[^@]*@", r"\1:***@", url)


def _study(obj: Objective, storage, study_name: str, seed: int, fingerprint: str):
    optuna = _optuna()
    sampler = optuna.samplers.TPESampler(seed=seed)
    pruner = optuna.pruners.HyperbandPruner(min_resource=1, max_resource=2, reduction_factor=3)
    study = _retry(lambda: optuna.create_study(study_name=study_name, storage=storage, sampler=sampler,
                                               pruner=pruner, direction="minimize", load_if_exists=True))
    old = study.user_attrs.get("fingerprint")
    if old is None:
        study.set_user_attr("fingerprint", fingerprint)
    elif old != fingerprint:
        raise ValueError(f"study {study_name!r} in this storage was made for another scene, data or "
                         "case; use a new output path or another --storage")
    return study


def _objective_fn(obj: Objective):
    optuna = _optuna()

    import os
    import socket

    process = f"{socket.gethostname()}:{os.getpid()}"

    def fn(trial):
        trial.set_user_attr("process", process)  # which process ran it (studies can be shared)
        params = {n: trial.suggest_float(n, lo, hi) for n, (lo, hi) in obj.free.items()}
        first = obj.state_errors(params, states=[0])[0]
        trial.report(first, step=1)
        if trial.should_prune():
            raise optuna.TrialPruned()
        rest = obj.state_errors(params, states=list(range(1, len(obj.states))))
        total = first + sum(rest)
        trial.report(total, step=2)
        return total

    return fn


def _finished(study):
    optuna = _optuna()
    return study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED))


def _worker(args):
    scene_toml, data_path, case, storage, study_name, seed, trials, fingerprint = args
    import tomllib

    from ..executors import set_kernel_threads
    from ..scene import Scene

    set_kernel_threads(1)  # one core per worker process

    scene = Scene.model_validate(tomllib.loads(scene_toml))
    obj = Objective(scene, read_tensile_csv(data_path, scene), case)
    study = _study(obj, storage_for(storage), study_name, seed, fingerprint)
    optuna = _optuna()
    cb = optuna.study.MaxTrialsCallback(trials, states=(optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED))
    if len(_finished(study)) < trials:
        study.optimize(_objective_fn(obj), n_trials=trials, callbacks=[cb])
    return len(_finished(study))


def fit_paper(obj: Objective, storage, study_name: str, seed: int, trials: int, fingerprint: str,
              workers: int = 1, scene=None, data_path=None, local: bool = True, progress=None) -> CaseFit:
    """The paper's protocol on one optuna study; resumes whatever the storage already holds."""
    optuna = _optuna()
    t0 = time.perf_counter()
    store = storage_for(storage)
    study = _study(obj, store, study_name, seed, fingerprint)
    if local:
        # A run killed mid-trial leaves it RUNNING; in a local single-run storage nothing else
        # can own it, so mark it failed (it is not counted, and is redone).
        for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
            study._storage.set_trial_state_values(t._trial_id, optuna.trial.TrialState.FAIL)
    done = len(_finished(study))
    if done < trials:
        if workers > 1:
            args = [(scene.to_toml(), str(data_path), obj.case, str(storage), study_name, seed + i, trials, fingerprint)
                    for i in range(workers)]
            with mp.get_context("spawn").Pool(workers) as pool:
                pool.map(_worker, args)
        else:
            cb = optuna.study.MaxTrialsCallback(trials, states=(optuna.trial.TrialState.COMPLETE,
                                                                optuna.trial.TrialState.PRUNED))
            callbacks = [cb] + ([progress] if progress else [])
            study.optimize(_objective_fn(obj), n_trials=trials - done, callbacks=callbacks)
    fin = _finished(study)
    pruned = sum(t.state == optuna.trial.TrialState.PRUNED for t in fin)
    best = study.best_trial
    return _finish(obj, "paper", dict(best.params), t0, trials=len(fin), pruned=pruned)


def output_and_data(scene, data_path, out, overwrite: bool, stage: str):
    """The result path (refused if it exists and ``overwrite`` is off) and the tensile data,
    which must hold two temperatures."""
    out = output_path(out, overwrite, stage)
    data = read_tensile_csv(data_path, scene)
    if len(data.states()) < 2:
        raise ValueError(f"{data_path}: {stage} needs data at two temperatures (found {data.states()})")
    return out, data


def fit_coupling(scene, data_path: str | Path, out: str | Path | None = None, *, case: str | None = None,
                 method: str | None = None, trials: int | None = None, seed: int | None = None,
                 storage: str | None = None, workers: int = 1, overwrite: bool = False,
                 command: str | None = None, progress=None, study: str | None = None,
                 worker: int | None = None) -> StageResult:
    """Fit one case, or ``case="all"`` (A1 A2 B1 B2 C1 C2); ``method`` = paper | fast | compare.

    The paper's route runs on an optuna study named ``<study>-<case>`` (default
    ``fit-coupling-<case>``) in ``storage``: a journal file beside the result by default, or any
    optuna URL (``sqlite:///f.db``, ``postgresql+psycopg2://user@host/db``, ``mysql+pymysql://...``).
    Processes on other machines that run the same command on the same storage join the study;
    together they stop at ``trials`` finished trials. ``worker`` (an index per process) seeds the
    sampler of this process on a shared storage (default: from host name and process id).
    """
    t_start = time.perf_counter()
    case = case or scene.fit.case
    method = method or scene.fit.method
    trials = trials or scene.fit.trials
    seed = scene.fit.seed if seed is None else seed
    if method not in ("paper", "fast", "compare"):
        raise ValueError(f"method = {method!r}: expected paper, fast or compare")
    cases = list(ALL_CASES) if case == "all" else [case]
    for c in cases:
        case_overrides(c)
    out, data = output_and_data(scene, data_path, out, overwrite, "fit-coupling")
    local = storage is None
    storage = storage or str(out.with_suffix(".optuna.journal"))
    # On a shared storage every process samples with its own seed (same seed, same proposals).
    sampler_seed = seed if local else seed + (worker if worker is not None else worker_offset())
    out.parent.mkdir(parents=True, exist_ok=True)
    from ..results import file_sha256

    fits: dict[str, dict[str, CaseFit]] = {}
    for c in cases:
        fits[c] = {}
        if method in ("fast", "compare"):
            nested = [fits[c[0] + "1"]["fast"].params] if c[1] == "2" and c[0] + "1" in fits else []
            fits[c]["fast"] = fit_fast(Objective(scene, data, c), seed=seed, starts=scene.fit.starts,
                                       extra_starts=nested)
        if method in ("paper", "compare"):
            fp = f"{scene.sha256()}:{file_sha256(data_path)}:{c}:{trials}"
            fits[c]["paper"] = fit_paper(Objective(scene, data, c), storage, f"{study or 'fit-coupling'}-{c}",
                                         sampler_seed, trials, fp,
                                         workers=workers, scene=scene, data_path=data_path, local=local,
                                         progress=progress)
    chosen = {c: min(f.values(), key=lambda x: x.objective) for c, f in fits.items()}
    best_case = min(chosen, key=lambda c: chosen[c].objective)
    unit = "-" if data.measured == "strain" else "N"
    content: dict = {
        "data": {"temperature": Dataset(data.temperature, "C"), "strain": Dataset(data.strain, "-"),
                 "force": Dataset(data.force, "N")},
        "measured": data.measured,
        "best_case": best_case,
        "storage": _redact(str(storage)),
        "sampler_seed": sampler_seed,
        "cases": {},
    }
    table = []
    for c, per in fits.items():
        g = {}
        for m, f in per.items():
            g[m] = {
                "params": dict(f.params),
                "prediction": Dataset(f.prediction, unit),
                "status": Dataset(f.point_status, ""),
                "objective": f.objective, "rmse": math.sqrt(f.objective / len(f.state_mse)),
                "wall_time_s": f.wall_time_s, "evaluations": f.evaluations, "trials": f.trials,
                "pruned": f.pruned, "at_bound": ",".join(f.at_bound), "fit_status": f.status,
            }
            table.append({"case": c, "method": m, "objective": f.objective, "wall_time_s": f.wall_time_s,
                          "trials": f.trials, "evaluations": f.evaluations, "params": f.params,
                          "at_bound": f.at_bound, "status": f.status})
        best_m = min(per, key=lambda m: per[m].objective)
        g["params"] = dict(per[best_m].params)
        g["best_method"] = best_m
        content["cases"][c] = g
    best = chosen[best_case]
    content["params"] = dict(best.params)
    content["prediction"] = Dataset(best.prediction, unit)
    content["status"] = Dataset(best.point_status, "")
    rmse = math.sqrt(float(np.mean((np.where(np.isfinite(best.prediction), best.prediction, 0) - data.values) ** 2)))
    wall = time.perf_counter() - t_start
    path = write_result(out, "fit-coupling", content, scene=scene, inputs={"tensile": data_path}, seed=seed,
                        wall_time_s=wall, overwrite=overwrite, command=command,
                        attrs={"rmse": rmse, "rmse_units": unit, "method": method, "case": case})
    params = dict(best.params)
    params.update(case_overrides(best_case))
    return StageResult("fit-coupling", best.status, path, params, best.prediction, rmse,
                       summary={"best_case": best_case, "table": table, "wall_time_s": wall,
                                "measured": data.measured, "unit": unit})
