"""What every worker process of a run holds: one shape for the oracle, the benchmark and DAgger.

:func:`kgp.parallel.pool.open_workers` hands a :class:`WorkerPayload` to each worker's setup once, so a
task carries only its item; the worker builds its checkers from it (:meth:`WorkerPayload.checker`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from kgp.collision import CollisionChecker
from kgp.parallel.checkers import worker_checker
from kgp.world.workspace import Workspace


@dataclass(frozen=True)
class Checking:
    """How a run's workers check states and motions (what :func:`~kgp.parallel.checkers.worker_checker` takes
    besides the workspace).

    Attributes:
        resolution_rad: the joint resolution [rad] of states along a motion.
        backend: the collision backend's name (:data:`kgp.backends.REGISTRY`).
        motion_check: ``sampled`` or ``certified``.
    """

    resolution_rad: float
    backend: str
    motion_check: str


@dataclass(frozen=True)
class WorkerPayload:
    """A run as its workers see it.

    Attributes:
        workspaces: the run's workspaces by name, in run order (one robot: every stage refuses a mix).
        settings: the stage's own settings (``OracleSettings``, ``BenchSettings``, DAgger's ``RoundSettings``).
        checking: how its checkers check (:class:`Checking`; DAgger's: the input dataset's, so labels are
            checked as its paths were).
        model: the network its planners use: a checkpoint path (each worker loads it once, for :attr:`robot`),
            the network itself (a run in this process), or None.
        motion: the worker's arm motion the problems are posed with (the oracle's), or None.
    """

    workspaces: dict[str, Workspace]
    settings: Any
    checking: Checking
    model: Any = None
    motion: Any = None

    @property
    def robot(self) -> str:
        """The run's robot (its workspaces')."""
        return next(iter(self.workspaces.values())).robot

    def checker(self, workspace: str, motion_check: str | None = None) -> CollisionChecker:
        """This worker's checker for the workspace named ``workspace`` (built once, :func:`worker_checker`);
        ``motion_check`` overrides :attr:`checking`'s (the oracle draws problems with sampled checks always)."""
        check = self.checking
        return worker_checker(self.workspaces[workspace], check.resolution_rad, check.backend,
                              check.motion_check if motion_check is None else motion_check)
