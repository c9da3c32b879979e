"""Workers: this process or a spawned pool, set up once per process, a bounded window of tasks.

Ray workers are tested through the oracle (tests/oracle/test_run.py), whose Ray test already pays for
``ray.init``: two runs in one Ray session, each set up with its own settings.
"""

from __future__ import annotations

import os

import pytest

from kgp.parallel.pool import LocalWorkers, WorkerLostError, open_workers, run_all, window

# -- tasks: module-level, so a spawned worker finds them by name -------------------------
_state: dict = {}


def _setup(payload, pooled: bool) -> None:
    _state.update(payload=payload, pooled=pooled, setups=_state.get("setups", 0) + 1)


def _task(item: int) -> tuple[int, int, object, bool, int]:
    return item, item * item, _state["payload"], _state["pooled"], os.getpid()


def _fails(item: int) -> int:
    raise ValueError(f"task {item} failed")


def _pid_then_sleep(item: int) -> int:
    import time

    if item == 0:
        return os.getpid()
    time.sleep(30)
    return item


@pytest.fixture(autouse=True)
def _clean():
    _state.clear()
    yield
    _state.clear()


def test_one_job_runs_in_this_process_in_order_after_one_setup():
    workers = open_workers(_setup, {"seed": 3}, jobs=1)
    try:
        results = list(run_all(workers, _task, range(10)))
    finally:
        workers.close()
    assert [r[:2] for r in results] == [(i, i * i) for i in range(10)]
    assert {r[2]["seed"] for r in results} == {3} and not any(r[3] for r in results)
    assert {r[4] for r in results} == {os.getpid()} and _state["setups"] == 1


def test_a_pool_sets_every_worker_up_and_returns_every_result_once():
    workers = open_workers(_setup, {"seed": 5}, jobs=2, tasks=50)
    try:
        assert isinstance(workers, LocalWorkers) and workers.workers == 2 and window(workers) == 4
        results = list(run_all(workers, _task, range(12)))
    finally:
        workers.close()
    assert sorted(r[:2] for r in results) == [(i, i * i) for i in range(12)]
    assert all(r[2] == {"seed": 5} and r[3] for r in results)  # the payload reached the workers; they know they are pooled
    assert os.getpid() not in {r[4] for r in results} and "setups" not in _state  # nothing ran here


def test_no_more_processes_than_tasks():
    workers = open_workers(_setup, None, jobs=8, tasks=1)
    assert workers.workers == 1
    workers.close()


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_failing_task_raises_its_error_in_the_writer(jobs):
    workers = open_workers(_setup, None, jobs=jobs)
    # every task fails: in this process the first one's error is raised; among two workers,
    # whichever finishes first (under load task 1 can beat task 0)
    first = "task 0 failed" if jobs == 1 else "task [0-2] failed"
    try:
        with pytest.raises(ValueError, match=first):
            list(run_all(workers, _fails, range(3)))
    finally:
        workers.close()


def test_tags_come_back_with_their_results():
    workers = open_workers(_setup, "p", jobs=1)
    workers.submit(_task, 2, "square")
    workers.submit(_task, 3, "other")
    assert [workers.next()[0], workers.next()[0]] == ["square", "other"]
    workers.close()


def test_a_worker_killed_mid_run_ends_the_wait_with_one_line():
    """kill -9 of a pool worker (as the out-of-memory killer does) used to leave the writer waiting forever
    for the task that died with it."""
    import signal
    import time

    workers = open_workers(_setup, {"seed": 1}, jobs=2, tasks=10)
    try:
        workers.submit(_pid_then_sleep, 0)
        _, pid = workers.next()
        workers.submit(_pid_then_sleep, 1)
        workers.submit(_pid_then_sleep, 2)
        time.sleep(0.5)
        os.kill(pid, signal.SIGKILL)
        started = time.perf_counter()
        with pytest.raises(WorkerLostError, match="worker process died"):
            workers.next()
        assert time.perf_counter() - started < 10
    finally:
        workers.close()
