"""How the kernel's points are split over threads.

The compiled per-chunk functions of the kernel (``_run_range``, ``_floor_range``) are serial and
release the GIL (``nogil``); :func:`run_chunked` splits the points of a call into chunks (whole
load paths when they are warm-started along them) and runs them on ``numba.get_num_threads()``
threads: the calling thread and helpers from one process-wide pool, each taking the next chunk
when it is free. Splitting in Python instead of numba's ``prange`` spares the parallel compiler
passes, which were most of the first compile. The result does not depend on the split: points
and paths are solved independently, each chunk counts its statuses in its own row.
"""

from __future__ import annotations

import concurrent.futures as cf
import threading
from collections.abc import Callable

#: Calls of fewer points run in the calling thread alone (starting helpers costs ~0.1 ms, about
#: a thousand warm-started points).
SERIAL_BELOW = 1024
#: Chunks per thread (more balance the load when points differ in cost; each costs one call).
CHUNKS_PER_THREAD = 4

_POOL: cf.ThreadPoolExecutor | None = None
_POOL_LOCK = threading.Lock()


def chunks(n: int, n_steps: int, warm: bool, nchunk: int) -> list[tuple[int, int]]:
    """At most ``nchunk`` ranges ``(lo, hi)`` of points covering the points 0 to n - 1 in order, each of
    whole groups of ``n_steps`` points when ``warm`` (a path is never split)."""
    if n <= 0:
        return []
    units = -(-n // n_steps) if warm else n
    per = -(-units // max(1, min(units, nchunk)))
    step = per * n_steps if warm else per
    return [(lo, min(n, lo + step)) for lo in range(0, n, step)]


def _pool() -> cf.ThreadPoolExecutor:
    global _POOL
    with _POOL_LOCK:
        if _POOL is None:
            import numba

            _POOL = cf.ThreadPoolExecutor(max(1, numba.config.NUMBA_NUM_THREADS), thread_name_prefix="tcpa-kernel")
        return _POOL


def run_chunked(n: int, n_steps: int, warm: bool, max_chunks: int, run: Callable[[int, int, int], None]) -> None:
    """``run(chunk, lo, hi)`` for every chunk of :func:`chunks` (at most ``max_chunks``), on the
    calling thread and ``numba.get_num_threads() - 1`` helpers; returns when all are done and
    raises the first error of any."""
    import numba

    threads = numba.get_num_threads()
    if threads <= 1 or n < SERIAL_BELOW:
        parts = chunks(n, n_steps, warm, 1)
    else:
        parts = chunks(n, n_steps, warm, min(CHUNKS_PER_THREAD * threads, max_chunks))
    if len(parts) <= 1:
        for lo, hi in parts:
            run(0, lo, hi)
        return
    todo = iter(enumerate(parts))
    lock = threading.Lock()

    def work() -> None:
        while True:
            with lock:
                item = next(todo, None)
            if item is None:
                return
            c, (lo, hi) = item
            run(c, lo, hi)

    helpers = [_pool().submit(work) for _ in range(min(threads, len(parts)) - 1)]
    try:
        work()
    finally:
        errors = [f.exception() for f in helpers]  # waits for every helper
    for e in errors:
        if e is not None:
            raise e
