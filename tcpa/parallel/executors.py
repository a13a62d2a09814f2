"""Where independent tasks run: this process, local worker processes, or a Dask cluster.

One interface for every kind (:class:`Executor`): ``submit(fn, *args)`` returns a future,
``as_completed(futures)`` yields them as they finish, ``close()`` ends the workers. The design
sweep (chunks of the geometry grid) and the bootstrap (one fit per resample) use it.

- ``in_process()``: tasks run one after another here, when their result is asked for; the
  compiled kernel uses every core through its own threads.
- ``local_processes(n)``: ``n`` spawned worker processes (``concurrent.futures``), each with one
  kernel thread so that ``n`` workers use ``n`` cores.
- ``dask(scheduler=..., workers=...)``: a Dask distributed cluster (the optional extra
  ``tcpa[dask]``): an existing scheduler at ``tcp://host:port``, or a ``LocalCluster`` of
  ``workers`` single-threaded worker processes started here.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from tcpa.errors import InputError, MissingExtraError


def set_kernel_threads(n: int | None) -> None:
    """Threads of the compiled kernel in this process (None: leave numba's default)."""
    if n is not None:
        import numba

        numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))


class _Done:
    """A finished (or failed) task of the in-process executor."""

    def __init__(self, fn, args):
        self._fn, self._args = fn, args
        self._value: Any = None
        self._error: BaseException | None = None
        self._ran = False

    def _run(self):
        if not self._ran:
            self._ran = True
            try:
                self._value = self._fn(*self._args)
            except Exception as exc:  # re-raised by result(), as a pool's future would
                self._error = exc

    def result(self):
        self._run()
        if self._error is not None:
            raise self._error
        return self._value


class Executor:
    """Runs tasks; see the module docstring for the kinds."""

    kind = "in-process"
    workers = 1
    #: kernel threads each task should use (None: the process default)
    task_threads: int | None = None

    def submit(self, fn: Callable, *args) -> Any:
        return _Done(fn, args)

    def as_completed(self, futures: Iterable) -> Iterator:
        for f in futures:
            f._run()
            yield f

    def close(self) -> None:
        pass

    def describe(self) -> str:
        return f"{self.kind} ({self.workers} worker{'s' if self.workers != 1 else ''})"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def in_process() -> Executor:
    return Executor()


def _init_worker(threads):
    set_kernel_threads(threads)


class LocalProcesses(Executor):
    kind = "local processes"
    task_threads = 1

    def __init__(self, workers: int):
        self.workers = int(workers)
        self._pool = cf.ProcessPoolExecutor(
            max_workers=self.workers, mp_context=mp.get_context("spawn"), initializer=_init_worker, initargs=(1,)
        )

    def submit(self, fn, *args):
        return self._pool.submit(fn, *args)

    def as_completed(self, futures):
        return cf.as_completed(list(futures))

    def close(self):
        self._pool.shutdown(wait=True, cancel_futures=True)


def local_processes(workers: int) -> Executor:
    return in_process() if int(workers) <= 1 else LocalProcesses(workers)


class Dask(Executor):
    kind = "dask"

    def __init__(self, scheduler: str | None = None, workers: int | None = None):
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise MissingExtraError("Dask is not installed: pip install 'tcpa[dask]'") from exc
        self._cluster = None
        if scheduler:
            self._client = Client(scheduler)
            self.task_threads = None  # remote workers keep their own setting (NUMBA_NUM_THREADS)
            self.where = scheduler
        else:
            n = int(workers or 1)
            self._cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
            self._client = Client(self._cluster)
            self.task_threads = 1
            self.where = "LocalCluster"
        info = self._client.scheduler_info()
        self.workers = max(1, len(info.get("workers", {})))

    def submit(self, fn, *args):
        # pure=False: every submission is computed (no deduplication by argument hash).
        return self._client.submit(fn, *args, pure=False)

    def as_completed(self, futures):
        from distributed import as_completed

        return as_completed(list(futures))

    def close(self):
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()

    def describe(self) -> str:
        return f"dask at {self.where} ({self.workers} workers)"


def make_executor(workers: int = 1, scheduler: str | None = None, dask_workers: int | None = None) -> Executor:
    """The executor the options name: ``scheduler`` or ``dask_workers`` select Dask, otherwise
    ``workers`` local processes (one: this process)."""
    if scheduler and dask_workers:
        raise InputError(
            "give either --scheduler (an existing Dask cluster) or --dask-workers "
            "(a LocalCluster started here), not both"
        )
    if scheduler or dask_workers:
        if dask_workers is not None and int(dask_workers) < 1:
            raise InputError(f"dask_workers = {dask_workers}: need at least 1")
        return Dask(scheduler=scheduler, workers=dask_workers)
    if int(workers) < 1:
        raise InputError(f"workers = {workers}: need at least 1")
    return local_processes(workers)
