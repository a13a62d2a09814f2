"""The paper's fit route: optuna, TPE sampler, Hyperband pruner, ``fit.trials`` trials (5000 in the
paper). The low-temperature state's error is reported at step 0 so the pruner can stop a trial
before the second state is solved. The study lives in storage beside the result (a journal file
by default, or any optuna URL), so an interrupted fit resumes where it stopped, and processes on
other machines with the same storage join the study."""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import time
from pathlib import Path

from tcpa.errors import InputError, StorageUnavailable
from tcpa.fitting.objective import CaseFit, Objective, _finish
from tcpa.io.data import read_tensile_csv
from tcpa.parallel.executors import set_kernel_threads
from tcpa.scene import scene_from_toml

log = logging.getLogger(__name__)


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
    if s == "memory":  # a study in this process only (a library call that writes no file)
        return optuna.storages.InMemoryStorage()
    if s.startswith("journal://"):
        return storage_for(s[len("journal://") :])
    if "://" in s:
        # Processes that start together race to create the schema of a new database: retry.
        import warnings

        with warnings.catch_warnings():  # the heartbeat is marked experimental in optuna
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            hb, grace = heartbeat()
            # pool_pre_ping: a connection the server dropped (a restart) is replaced, not used.
            return _retry(
                lambda: optuna.storages.RDBStorage(
                    s, heartbeat_interval=hb, grace_period=grace, engine_kwargs={"pool_pre_ping": True}
                )
            )
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    return JournalStorage(JournalFileBackend(s))


def heartbeat() -> tuple[int, int]:
    """(interval, grace) [s] of the trials' heartbeat on a database storage: a trial whose process
    died is marked failed once its heartbeat is ``grace`` old. ``$TCPA_OPTUNA_HEARTBEAT``
    ("interval,grace") overrides the default 60, 180."""
    env = os.environ.get("TCPA_OPTUNA_HEARTBEAT")
    if not env:
        return 60, 180
    try:
        hb, grace = (int(x) for x in env.split(","))
    except ValueError:
        raise InputError(f"TCPA_OPTUNA_HEARTBEAT = {env!r}: expected 'interval,grace' in whole seconds") from None
    return hb, grace


#: How long a fit keeps retrying a storage that stopped answering [s] ($TCPA_STORAGE_RETRY_S).
STORAGE_RETRY_S = 60.0


def optimize(make_study, fn, trials: int, callbacks=(), what: str = "study") -> object:
    """``study.optimize`` up to ``trials`` finished trials, surviving a storage that goes away
    and comes back (a database restart): on a storage error the study is loaded again and the
    optimisation continues, with backoff, for up to ``$TCPA_STORAGE_RETRY_S`` seconds; then one
    :class:`~tcpa.errors.StorageUnavailable` says so (the finished trials stay in the storage, and the same
    command continues the study)."""
    optuna = _optuna()
    from sqlalchemy.exc import SQLAlchemyError

    budget = float(os.environ.get("TCPA_STORAGE_RETRY_S", STORAGE_RETRY_S))
    with QuietStorageErrors(SQLAlchemyError, optuna.exceptions.StorageInternalError):
        return _optimize_loop(optuna, make_study, fn, trials, callbacks, what, budget, SQLAlchemyError)


def _optimize_loop(optuna, make_study, fn, trials, callbacks, what, budget, db_error):
    """The retry loop of :func:`optimize`."""
    import random

    t_fail, wait = None, 0.5
    while True:
        try:
            study = make_study()
            if t_fail is not None:
                log.info("%s: the storage answers again", what)
                t_fail, wait = None, 0.5
            done = len(_finished(study))
            if done < trials:
                cb = optuna.study.MaxTrialsCallback(
                    trials, states=(optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
                )
                study.optimize(fn, n_trials=trials - done, callbacks=[cb, *callbacks])
            return study
        except Exception as err:  # noqa: BLE001 - optuna may mask a storage error behind another
            exc = _storage_error(err, db_error)
            if exc is None:
                raise
            if t_fail is None:
                t_fail = time.monotonic()
                log.warning("%s: the storage stopped answering; retrying for up to %g s", what, budget)
            if time.monotonic() - t_fail > budget:
                short = str(getattr(exc, "orig", exc)).strip().splitlines()[0]
                raise StorageUnavailable(
                    f"{what}: the storage stopped answering for {budget:g} s ({short}); its "
                    "finished trials are kept: run the same command again to continue the "
                    "study"
                ) from None
            time.sleep(wait * (1 + random.random()))
            wait = min(2 * wait, 5.0)


class QuietStorageErrors:
    """While a study runs, a storage error (a database that went away) is reported once, by the
    optimisation loop that meets it (it retries, or ends in one line): not also as a thread
    traceback of optuna's heartbeat thread, nor as the traceback optuna logs for a trial that
    failed on it. Any other error is printed and logged as usual."""

    def __init__(self, *kinds: type):
        self.kinds = kinds

    def _is_storage(self, exc) -> bool:
        return exc is not None and any(_storage_error(exc, k) is not None for k in self.kinds)

    def filter(self, record) -> bool:  # a logging filter on optuna's handlers
        return not (record.exc_info and self._is_storage(record.exc_info[1]))

    def __enter__(self):
        import logging
        import threading

        self.previous = threading.excepthook

        def hook(args):
            if not self._is_storage(args.exc_value):
                self.previous(args)

        threading.excepthook = hook
        self.handlers = list(logging.getLogger("optuna").handlers)
        for h in self.handlers:
            h.addFilter(self)
        return self

    def __exit__(self, *exc):
        import threading

        threading.excepthook = self.previous
        for h in self.handlers:
            h.removeFilter(self)
        return False


def _storage_error(err: BaseException, kind: type) -> BaseException | None:
    """The storage error ``err`` is or was raised while handling (optuna's trial bookkeeping can
    raise an error of its own while a database error propagates), or None."""
    seen = set()
    while err is not None and id(err) not in seen:
        if isinstance(err, kind):
            return err
        seen.add(id(err))
        err = err.__cause__ or err.__context__
    return None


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


def redact(url: str) -> str:
    """A storage URL without its password (it goes into result files)."""
    import re

    return re.sub(r"(://[^:/@]+):[^@]*@", r"\1:***@", url)


def _study(obj: Objective, storage, study_name: str, seed: int, fingerprint: str):
    optuna = _optuna()
    from tcpa.fitting.tpe import paper_pruner, paper_sampler

    sampler, pruner = paper_sampler(seed), paper_pruner()
    study = _retry(
        lambda: optuna.create_study(
            study_name=study_name,
            storage=storage,
            sampler=sampler,
            pruner=pruner,
            direction="minimize",
            load_if_exists=True,
        )
    )
    old = study.user_attrs.get("fingerprint")
    if old is None:
        study.set_user_attr("fingerprint", fingerprint)
    elif old != fingerprint:
        raise InputError(
            f"study {study_name!r} in this storage was made for another scene, data or "
            "case; use a new output path or another --storage"
        )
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
    set_kernel_threads(1)  # one core per worker process
    scene = scene_from_toml(scene_toml)
    obj = Objective(scene, read_tensile_csv(data_path, scene), case)
    study = optimize(
        lambda: _study(obj, storage_for(storage), study_name, seed, fingerprint),
        _objective_fn(obj),
        trials,
        what=f"study {study_name} on {redact(str(storage))}",
    )
    return len(_finished(study))


def fit_paper(
    obj: Objective,
    storage,
    study_name: str,
    seed: int,
    trials: int,
    fingerprint: str,
    workers: int = 1,
    scene=None,
    data_path=None,
    local: bool = True,
    progress=None,
) -> CaseFit:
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
            args = [
                (scene.to_toml(), str(data_path), obj.case, str(storage), study_name, seed + i, trials, fingerprint)
                for i in range(workers)
            ]
            with mp.get_context("spawn").Pool(workers) as pool:
                pool.map(_worker, args)
        else:
            studies = iter([study])  # this one first; a fresh load of it after a storage error

            def make():
                return next(studies, None) or _study(obj, storage_for(storage), study_name, seed, fingerprint)

            study = optimize(
                make,
                _objective_fn(obj),
                trials,
                callbacks=[progress] if progress else [],
                what=f"study {study_name} on {redact(str(storage))}",
            )
    fin = _finished(study)
    pruned = sum(t.state == optuna.trial.TrialState.PRUNED for t in fin)
    best = study.best_trial
    return _finish(obj, "paper", dict(best.params), t0, trials=len(fin), pruned=pruned)
