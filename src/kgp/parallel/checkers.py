"""Each worker process's collision checkers: built on first use, kept for the next task.

A checker costs a backend (a pybullet client, or the fast checker's compiled scene) to build,
so a worker keeps the few it used last. The key holds everything that changes what a checker
answers: the workspace as YAML (its boxes, base, robot and the worker's arm, if any), the
resolution [rad], the backend and the motion check. A second run in the same process with
another resolution gets its own checker, never the first run's.
"""

from __future__ import annotations

from kgp.collision import CollisionChecker
from kgp.world.workspace import Workspace

#: Checkers a worker keeps open; tasks arrive grouped by workspace, so a few suffice.
KEPT = 4

_checkers: dict[tuple[str, float, str, str], CollisionChecker] = {}


def checker_key(workspace: Workspace, resolution: float, backend: str, motion_check: str) -> tuple[str, float, str, str]:
    """What decides a checker's answers: (workspace YAML, resolution [rad], backend, motion check)."""
    return (workspace.to_yaml(), float(resolution), backend, motion_check)


def worker_checker(workspace: Workspace, resolution: float, backend: str = "fast",
                   motion_check: str = "sampled") -> CollisionChecker:
    """This process's checker for ``workspace`` with these settings; the oldest of :data:`KEPT` is closed."""
    key = checker_key(workspace, resolution, backend, motion_check)
    checker = _checkers.get(key)
    if checker is None:
        if len(_checkers) >= KEPT:
            _checkers.pop(next(iter(_checkers))).close()
        checker = _checkers[key] = CollisionChecker(workspace, resolution=resolution, backend=backend,
                                                    motion_check=motion_check)
    return checker


def open_checkers() -> int:
    """How many checkers this process keeps open now."""
    return len(_checkers)


def close_checkers() -> None:
    """Close every kept checker of this process."""
    while _checkers:
        _checkers.pop(next(iter(_checkers))).close()
