"""The executor of the independent fits (validate, transfers, fit-thermal): this process and
worker processes. Every result arrives in order and is the task's own, wherever it ran; this
process runs the tasks no worker has taken while it waits; a failure is raised at its result."""

from __future__ import annotations

import os
import time

import pytest

from tcpa.parallel.executors import HereAndProcesses, here_and_processes, in_process


def _square(x: int, pause_s: float = 0.0) -> tuple[int, int]:
    time.sleep(pause_s)
    return x * x, os.getpid()


def _fail(x: int) -> int:
    raise ValueError(f"task {x} failed")


def test_results_in_order_from_both_this_process_and_a_worker():
    with here_and_processes(2) as ex:
        assert isinstance(ex, HereAndProcesses)
        futures = [ex.submit(_square, x, 0.3) for x in range(6)]
        out = [f.result() for f in futures]
        late = ex.submit(_square, 7)  # a task given after results were asked for runs too
        assert late.result()[0] == 49
    assert [v for v, _ in out] == [x * x for x in range(6)]
    where = {pid for _, pid in out}
    assert os.getpid() in where  # this process worked while it waited
    assert len(where) == 2  # and the worker did too


def test_a_failure_is_raised_at_its_own_result():
    with here_and_processes(2) as ex:
        ok = ex.submit(_square, 3)
        bad = ex.submit(_fail, 4)
        assert ok.result()[0] == 9
        with pytest.raises(ValueError, match="task 4 failed"):
            bad.result()


def test_one_worker_is_this_process_alone():
    ex = here_and_processes(1)
    assert type(ex) is type(in_process())
    assert ex.submit(_square, 5).result() == (25, os.getpid())
