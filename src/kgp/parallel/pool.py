"""Tasks on workers: this process, a local process pool, or Ray tasks; one writer gets the results.

A run opens its workers with :func:`open_workers`, giving a *setup*: a module-level
function called once in every worker process with the run's *payload* (its
workspaces, settings, model ...) before the first task, so tasks carry only their
own item. Then it either submits tasks itself (``submit`` / ``next``, for a run
whose tasks depend on each other) or lets :func:`run_all` keep a window of tasks in
flight. At most ``2 x workers`` tasks are in flight (:func:`window`): a stop
loses little, and results stream back in order of completion.

Ctrl-C reaches only the writer (pool workers ignore SIGINT): it raises
KeyboardInterrupt in ``next``, the run's ``finally`` calls ``close``, which stops the
workers and releases the pool's semaphores at once, so the CLI can end with
``kgp: interrupted`` (exit 130) and no "leaked semaphore" warning.
"""

from __future__ import annotations

import gc
import logging
import multiprocessing
import os
import queue
import signal
import uuid
from collections.abc import Callable, Iterable, Iterator
from typing import Any, Protocol

from kgp.errors import InputError, KgpError

log = logging.getLogger(__name__)

#: ``setup(payload, pooled)``: prepares a worker process for a run; ``pooled`` is True where the
#: process is one of several workers (one core each: it should not start threads of its own).
Setup = Callable[[Any, bool], None]


class Workers(Protocol):
    """Where a run's tasks execute."""

    #: Processes (or Ray CPUs) running tasks.
    workers: int

    def submit(self, function: Callable[[Any], Any], item: Any, tag: str = "") -> None:
        """Run ``function(item)`` on a worker; its result comes back from :meth:`next` with ``tag``."""

    def next(self) -> tuple[str, Any]:
        """``(tag, result)`` of the next finished task; re-raises a task's exception."""

    def close(self) -> None:
        """Stop every worker; tasks still running are dropped."""


def window(workers: Workers) -> int:
    """Most tasks in flight at once: enough to keep every worker busy while results come back."""
    return max(2, 2 * workers.workers)


def run_all(workers: Workers, function: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
    """``function(item)`` for every item, started in order, at most :func:`window` in flight; results as they finish."""
    waiting = list(items)
    waiting.reverse()
    running, limit = 0, window(workers)
    while waiting or running:
        while waiting and running < limit:
            workers.submit(function, waiting.pop())
            running += 1
        _, result = workers.next()
        running -= 1
        yield result


def open_workers(setup: Setup, payload: Any, jobs: int = 0, tasks: int | None = None,
                 ray_address: str | None = None) -> Workers:
    """The workers of one run.

    Args:
        setup: a module-level function (the pool pickles it by name), called once per worker process.
        jobs: local worker processes; 0 means all cores; 1 runs every task in this process.
        tasks: tasks in the run, if known: no more processes than tasks are started.
        ray_address: run the tasks as Ray tasks on this cluster (``auto`` or ``host:port``) instead.
    """
    if ray_address is not None:
        return RayWorkers(setup, payload, ray_address)
    count = jobs if jobs > 0 else (os.cpu_count() or 1)
    if tasks is not None:
        count = max(1, min(count, tasks))
    return LocalWorkers(setup, payload, count)


def _one_core() -> None:
    """Keep a worker to one core: the fast checker's threads would fight the other workers."""
    from kgp.geometry.scene import set_threads  # numba loads with the checker anyway

    set_threads(1)


def _start_pool_worker(setup: Setup, payload: Any) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the writer handles Ctrl-C and stops the pool
    _one_core()
    setup(payload, True)


class WorkerLostError(KgpError):
    """A pool worker process ended during a run (killed, e.g. by the out-of-memory killer, or crashed)."""


class LocalWorkers:
    """``workers`` spawned processes, or this process for ``workers == 1``.

    A worker that dies (kill -9, the out-of-memory killer, a crash in native code) takes its task
    with it, and ``multiprocessing.Pool`` would start a new worker and wait for that task forever.
    Pool workers never end on their own during a run, so :meth:`next` watches them while it waits:
    a worker that ended, or a new one in its place, raises :class:`WorkerLostError` (one line;
    what the run wrote so far stays, and the same command resumes it).
    """

    def __init__(self, setup: Setup, payload: Any, workers: int) -> None:
        self.workers = workers
        self._pool = None
        self._done: queue.Queue = queue.Queue()
        if workers == 1:
            setup(payload, False)
        else:
            # spawn, not fork: the writer may already run threads (the progress bar), torch and OMPL.
            context = multiprocessing.get_context("spawn")
            self._pool = context.Pool(workers, initializer=_start_pool_worker, initargs=(setup, payload))
            self._pids = self._worker_pids()

    def submit(self, function: Callable[[Any], Any], item: Any, tag: str = "") -> None:
        if self._pool is None:
            self._done.put((tag, function(item), None))
            return
        self._pool.apply_async(
            function, (item,), callback=lambda result: self._done.put((tag, result, None)),
            error_callback=lambda error: self._done.put((tag, None, error)),
        )

    def next(self) -> tuple[str, Any]:
        while True:
            try:
                tag, result, error = self._done.get(timeout=0.5)  # a timeout keeps Ctrl-C responsive
            except queue.Empty:
                self._check_workers()
                continue
            if error is not None:
                raise error
            return tag, result

    def _processes(self) -> list:
        return list(getattr(self._pool, "_pool", ()))  # the pool's worker processes (CPython's Pool keeps them there)

    def _worker_pids(self) -> set[int]:
        return {process.pid for process in self._processes()}

    def _check_workers(self) -> None:
        """WorkerLostError if a worker ended or was replaced since the pool started."""
        if self._pool is None:
            return
        ended = [process.exitcode for process in self._processes() if process.exitcode is not None]
        if ended or self._worker_pids() != self._pids:
            code = ended[0] if ended else None  # None: the pool replaced it before its exit code was seen
            how = f" (killed by signal {-code})" if code is not None and code < 0 else f" (exit code {code})" if code else ""
            raise WorkerLostError(f"a worker process died{how}: killed (the out-of-memory killer sends signal 9) or "
                                  "crashed; what the run wrote so far is kept: run the same command again to resume")

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None
            # Release the pool's semaphores now: the CLI ends with os._exit, and the
            # resource tracker would otherwise warn about them on the user's terminal.
            gc.collect()


#: The run this Ray worker process was set up for (a Ray worker outlives a run).
_ray_run: str | None = None


def _ray_task(run: str, payload_ref: list, setup: Setup, function: Callable[[Any], Any], item: Any) -> Any:
    """Ray task body: set this worker process up for ``run`` (once), then run ``function(item)``."""
    global _ray_run
    if _ray_run != run:
        import ray

        _one_core()  # each task holds one CPU of the cluster
        setup(ray.get(payload_ref[0]), True)
        _ray_run = run
    return function(item)


class RayWorkers:
    """Ray tasks on an existing cluster (``address``), or on the instance this process already started."""

    def __init__(self, setup: Setup, payload: Any, address: str) -> None:
        try:
            import ray
        except ImportError:
            raise InputError("--ray needs the optional Ray extra: pip install 'kgp[ray]'") from None
        self._ray = ray
        if not ray.is_initialized():
            ray.init(address=address, log_to_driver=False, logging_level=logging.WARNING, include_dashboard=False)
        self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._remote = ray.remote(num_cpus=1)(_ray_task)
        self._setup = setup
        # In a list, so that Ray hands tasks the reference and only a worker's first task fetches the payload.
        self._payload = [ray.put(payload)]
        self._run = uuid.uuid4().hex
        self._running: dict = {}

    def submit(self, function: Callable[[Any], Any], item: Any, tag: str = "") -> None:
        ref = self._remote.remote(self._run, self._payload, self._setup, function, item)
        self._running[ref] = tag

    def next(self) -> tuple[str, Any]:
        ready, _ = self._ray.wait(list(self._running), num_returns=1)
        tag = self._running.pop(ready[0])
        return tag, self._ray.get(ready[0])

    def close(self) -> None:
        for ref in self._running:
            self._ray.cancel(ref, force=True)
        self._running = {}
