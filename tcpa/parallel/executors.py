"""Where independent tasks run: this process, local worker processes, or a Dask cluster.

One interface for every kind (:class:`Executor`): ``submit(fn, *args)`` returns a future,
``as_completed(futures)`` yields them as they finish, ``close()`` ends the workers. The design
sweep (chunks of the geometry grid) and the bootstrap (one fit per resample) use it.

- ``in_process()``: tasks run one after another here, when their result is asked for; the
  compiled kernel uses every core through its own threads.
- ``local_processes(n)``: ``n`` spawned worker processes (``concurrent.futures``), each with one
  kernel thread so that ``n`` workers use ``n`` cores.
- ``here_and_processes(n)``: this process and ``n - 1`` workers (the independent fits of
  ``validate``, transfers, ``fit-thermal``); ``prestart(n, modules)`` starts those workers before
  the stage is imported (the command line does, when the command starts; forked on Linux while
  numba is not yet imported and this process has one thread, else spawned), and the stage's
  executor takes them (``started_processes``).
- ``dask(scheduler=..., workers=...)``: a Dask distributed cluster (the optional extra
  ``tcpa[dask]``): an existing scheduler at ``tcp://host:port``, or a ``LocalCluster`` of
  ``workers`` single-threaded worker processes started here.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import time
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

    def done(self) -> bool:
        return self._ran

    def taken(self) -> bool:
        """Whether the task has started (here: run)."""
        return self._ran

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

    def submit(self, fn: Callable, *args, priority: int = 0) -> Any:
        """Run ``fn(*args)`` as a task; ``priority``: where an executor keeps a queue (this
        process and workers), tasks of a lower number are handed out first (the same result)."""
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

    def __init__(self, workers: int, start: str = "spawn"):
        self.workers = int(workers)
        self.warming: list[cf.Future] = []  # the warm-up tasks of a pool started ahead (prestart)
        self._pool = cf.ProcessPoolExecutor(
            max_workers=self.workers, mp_context=mp.get_context(start), initializer=_init_worker, initargs=(1,)
        )

    def submit(self, fn, *args, priority: int = 0):
        return self._pool.submit(fn, *args)

    def as_completed(self, futures):
        return cf.as_completed(list(futures))

    def close(self):
        self._pool.shutdown(wait=True, cancel_futures=True)

    def end(self) -> None:
        """Close without waiting: the workers are stopped where they are (a pool started ahead
        that no stage took)."""
        from multiprocessing.connection import wait

        procs = list(getattr(self._pool, "_processes", {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            p.terminate()
        # A process's sentinel is ready once it has exited, whichever thread reaps it (the pool's
        # own thread joins them too: ``is_alive`` may briefly read a process it reaped as alive).
        # ``wait`` returns when one is ready: until every one is, for 5 s at most.
        pending = [p.sentinel for p in procs]
        deadline = time.monotonic() + 5.0
        while pending and (left := deadline - time.monotonic()) > 0:
            ready = wait(pending, timeout=left)
            pending = [s for s in pending if s not in ready]
        for p in procs:
            p.join(timeout=0)


def local_processes(workers: int) -> Executor:
    return in_process() if int(workers) <= 1 else LocalProcesses(workers)


class _Shared:
    """A task of :class:`HereAndProcesses`: waiting, on a worker process, or run here."""

    def __init__(self, owner: HereAndProcesses, fn, args, priority: int = 0):
        self._owner, self._fn, self._args, self.priority = owner, fn, args, priority
        self.future: cf.Future | None = None  # set when a worker process has it
        self.here: _Done | None = None  # set when this process ran it

    def done(self) -> bool:
        return self.here is not None or (self.future is not None and self.future.done())

    def taken(self) -> bool:
        """Whether a worker or this process has started the task."""
        return self.here is not None or self.future is not None

    def result(self):
        return self._owner._result_of(self)


#: Worker pools started ahead of a stage (:func:`prestart`), waiting for it to take them.
_AHEAD: list[LocalProcesses] = []


def _warm(modules: tuple[str, ...]) -> None:
    """A worker's first task from :func:`prestart`: import ``modules`` and load the kernel."""
    import importlib

    for m in modules:
        importlib.import_module(m)
    from tcpa.solver.kernel.build import kernel_for

    kernel_for().compile()


def prestart(workers: int, modules: tuple[str, ...] = ()) -> None:
    """Start the ``workers - 1`` worker processes of a coming :func:`here_and_processes` now, each
    importing ``modules`` (the stage's) and loading the kernel while this process imports the
    rest, so that they take the stage's first tasks ready. The stage takes them if it asks for
    as many; the caller ends those no stage took with :func:`end_ahead` (the command line, when
    the command ends: at exit the interpreter would first wait for their tasks)."""
    n = int(workers) - 1
    if n < 1 or _AHEAD:
        return
    # (multiprocessing flushes this process's buffered output before it forks: not written twice)
    pool = LocalProcesses(n, "fork" if _fork_safe() else "spawn")
    pool.warming = [pool.submit(_warm, tuple(modules)) for _ in range(n)]
    _AHEAD.append(pool)


def _fork_safe() -> bool:
    """Whether workers may be forked from this process (a copy of it, without a fresh interpreter
    that imports everything again): on Linux, before numba is imported and while this process has
    one thread (a forked copy of a running thread pool would wait on threads it does not have)."""
    import sys
    import threading

    return sys.platform.startswith("linux") and "numba" not in sys.modules and threading.active_count() == 1


def started_processes(workers: int) -> LocalProcesses:
    """``workers`` local worker processes: the pool :func:`prestart` started if it has as many
    (one of another size is ended), else a new one."""
    if _AHEAD:
        pool = _AHEAD.pop()
        if pool.workers == workers:
            return pool
        pool.end()
    return LocalProcesses(workers)


def end_ahead() -> None:
    """End the worker pools :func:`prestart` started that no stage took, without waiting for them."""
    while _AHEAD:
        _AHEAD.pop().end()


class HereAndProcesses(Executor):
    """``workers - 1`` worker processes (one kernel thread each) and this process. Waiting tasks
    are kept by priority (lower first; in the order given within one). The workers take them
    from the front, one at a time each (the next is handed over when one finishes; a worker
    started ahead that is still warming up gets none); while this process waits for a result it
    runs that task if no worker has taken it, else the last task no worker has taken (with one
    kernel thread), so that it works instead of waiting and one worker fewer has to start. A
    task's result does not depend on where it ran."""

    kind = "this process and local processes"
    task_threads = 1

    def __init__(self, workers: int):
        import threading

        self.workers = int(workers)
        self._pool = started_processes(self.workers - 1)
        self._waiting: list[_Shared] = []
        self._lock = threading.Lock()
        # tasks on the workers: at first the warm-up of workers started ahead (a task handed to a
        # worker still starting would wait there while this process could run it)
        warming = [f for f in self._pool.warming if not f.done()]
        self._busy = len(warming)
        for f in warming:
            f.add_done_callback(self._hand_over)

    def submit(self, fn, *args, priority: int = 0):
        t = _Shared(self, fn, args, priority)
        with self._lock:
            # after every waiting task of its priority or a more urgent one
            at = len(self._waiting)
            while at and self._waiting[at - 1].priority > priority:
                at -= 1
            self._waiting.insert(at, t)
        self._hand_over()
        return t

    def _hand_over(self, _finished=None) -> None:
        """Give waiting tasks to free workers (also called as each worker's task finishes)."""
        handed = []
        with self._lock:
            if _finished is not None:
                self._busy -= 1
            while self._waiting and self._busy < self.workers - 1:
                t = self._waiting.pop(0)
                try:
                    t.future = self._pool.submit(t._fn, *t._args)
                except RuntimeError:  # the pool is shutting down: this process runs what is left
                    self._waiting.insert(0, t)
                    break
                self._busy += 1
                handed.append(t.future)
        # Outside the lock: a task that has already finished calls back here at once.
        for f in handed:
            f.add_done_callback(self._hand_over)

    def _take_last(self) -> _Shared | None:
        with self._lock:
            return self._waiting.pop() if self._waiting else None

    def _run_here(self, t: _Shared) -> None:
        import numba

        before = numba.get_num_threads()
        set_kernel_threads(1)
        try:
            t.here = _Done(t._fn, t._args)
            t.here._run()
        finally:
            numba.set_num_threads(before)

    def _result_of(self, t: _Shared):
        while not t.done():
            if t.future is None:  # no worker has it: run it here
                with self._lock:
                    mine = t in self._waiting
                    if mine:
                        self._waiting.remove(t)
                if mine:
                    self._run_here(t)
                    continue
            other = self._take_last()
            if other is None:
                break
            self._run_here(other)
        if t.here is not None:
            return t.here.result()
        assert t.future is not None
        return t.future.result()

    def as_completed(self, futures):
        futures = list(futures)
        for f in futures:
            f.result()
            yield f

    def close(self):
        self._pool.close()


def wait_for_any(futures: Iterable) -> None:
    """Wait until one of the futures of :func:`here_and_processes` (or :func:`in_process`) is
    done, working meanwhile: this process runs the first that nobody has started, or else waits
    for (and helps with) the first that is running."""
    pending = [f for f in futures if not f.done()]
    if pending:
        idle = [f for f in pending if not f.taken()]
        (idle or pending)[0].result()


def processes(workers: int) -> str:
    """How :func:`here_and_processes` runs on ``workers``, in words."""
    n = int(workers)
    return "this process" if n <= 1 else f"{n} processes (this one and {n - 1} worker{'s' if n > 2 else ''})"


def here_and_processes(workers: int) -> Executor:
    """This process and ``workers - 1`` worker processes (:class:`HereAndProcesses`); one: this
    process alone."""
    return in_process() if int(workers) <= 1 else HereAndProcesses(workers)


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

    def submit(self, fn, *args, priority: int = 0):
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
