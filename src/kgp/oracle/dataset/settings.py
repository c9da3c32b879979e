"""The settings of an oracle run (the file's root attributes): :class:`OracleSettings`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from kgp.contract.convergence import OFF, Convergence, ConvergenceError, convergence_spec, parse_convergence
from kgp.errors import FormatError, SettingsMismatchError


@dataclass(frozen=True)
class OracleSettings:
    """Everything that decides what a run computes; a file is only resumed with equal settings.

    Attributes:
        planner: OMPL planner name (see :data:`kgp.contract.ompl.PLANNERS`).
        time_limit_s: solve budget per problem [s].
        simplify: whether OMPL's path simplification ran after each solve.
        seed: run seed; problem seeds derive from it.
        resolution_rad: joint step [rad] of motion validation.
        allow_trivial: whether start/goal pairs joined by a valid straight motion were kept.
        robot: the robot's name (:attr:`kgp.robot.Robot.name`), the workspaces'; always given.
        backend: the collision checker backend (``fast`` or ``pybullet``), the file's ``backend``
            attribute; a file written before the rename has it as ``checker``, one without either
            was made before there was a choice, with pybullet.
        motion_check: ``sampled`` or ``certified`` (see :class:`kgp.collision.CollisionChecker`);
            a file without it was sampled.
        converge: the convergence stop of the anytime planner, ``REL:WINDOW``
            (:class:`kgp.contract.convergence.Convergence`: stop once the best cost fell by at
            most REL over the last WINDOW seconds, ``time_limit_s`` the upper bound), stored
            in its canonical spelling; ``off`` (the default here, and what a file without the
            attribute was made with): every solve runs for the whole ``time_limit_s``.
            ``kgp oracle``'s own default is :data:`kgp.cli.oracle.DEFAULT_CONVERGE`.
        queries: how problems are drawn (:data:`kgp.sampling.task_queries.QUERY_MODES`): ``uniform`` (what a file
            without the attribute was made with), ``task`` or ``mixed``.

    Raises:
        ConvergenceError: ``converge`` is neither ``off`` nor a valid ``REL:WINDOW``.
    """

    planner: str = "rrtstar"
    time_limit_s: float = 1.0
    simplify: bool = True
    seed: int = 0
    resolution_rad: float = 0.01
    allow_trivial: bool = False
    robot: str = field(kw_only=True)  # always given: the workspaces' robot, never assumed
    backend: str = "fast"
    motion_check: str = "sampled"
    converge: str = OFF
    queries: str = "uniform"

    def __post_init__(self) -> None:
        object.__setattr__(self, "converge", convergence_spec(parse_convergence(self.converge)))  # one spelling per rule

    @property
    def convergence(self) -> Convergence | None:
        """The convergence stop (None: a fixed budget)."""
        return parse_convergence(self.converge)

    def to_attrs(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_attrs(cls, attrs: dict[str, Any], source: str) -> OracleSettings:
        values = {}
        for f in fields(cls):
            if f.name == "backend" and f.name not in attrs:
                values[f.name] = plain(attrs.get("checker", "pybullet"), f.type)  # the old name; absent: made before the fast backend
                continue
            if f.name == "motion_check" and f.name not in attrs:
                values[f.name] = "sampled"  # made before certified motion checks existed
                continue
            if f.name == "queries" and f.name not in attrs:
                values[f.name] = "uniform"  # made before task-like queries existed
                continue
            if f.name == "converge" and f.name not in attrs:
                values[f.name] = OFF  # made before the convergence stop existed: the whole budget
                continue
            if f.name not in attrs:
                raise FormatError(f"{source}: missing root attribute {f.name!r}")
            raw = attrs[f.name]
            values[f.name] = plain(raw, f.type)
        try:
            return cls(**values)
        except ConvergenceError as error:
            raise FormatError(f"{source}: root attribute 'converge': {error}") from None

    def check_same(self, other: OracleSettings, source: str) -> None:
        """Raise SettingsMismatchError naming every setting where ``other`` (now) differs from self (file)."""
        diffs = []
        for f in fields(self):
            mine, theirs = getattr(self, f.name), getattr(other, f.name)
            same = math.isclose(mine, theirs, rel_tol=0, abs_tol=1e-12) if isinstance(mine, float) else mine == theirs
            if not same:
                diffs.append(f"{f.name} {mine!r} there, {theirs!r} now")
        if diffs:
            raise SettingsMismatchError(
                f"{source} was made with other settings ({'; '.join(diffs)}); "
                "rerun with the file's settings to resume it, or choose another --out"
            )


def plain(value: Any, kind: Any) -> Any:
    """HDF5 attribute -> Python value of the dataclass field's type."""
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, np.generic):
        value = value.item()
    kind = kind if isinstance(kind, str) else getattr(kind, "__name__", str(kind))
    return {"str": str, "float": float, "int": int, "bool": bool}.get(kind, lambda v: v)(value)
