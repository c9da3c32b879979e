"""The settings of an oracle run (the file's root attributes): :class:`OracleSettings`."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from kgp.errors import FormatError, SettingsMismatchError


@dataclass(frozen=True)
class OracleSettings:
    """Everything that decides what a run computes; a file is only resumed with equal settings.

    Attributes:
        planner: OMPL planner name (see :data:`kgp.planning.ompl.PLANNERS`).
        time_limit_s: solve budget per problem [s].
        simplify: whether OMPL's path simplification ran after each solve.
        seed: run seed; problem seeds derive from it.
        resolution_rad: joint step [rad] of motion validation.
        allow_trivial: whether start/goal pairs joined by a valid straight motion were kept.
        robot: robot model name.
        checker: the collision checker backend (``fast`` or ``pybullet``); a file without the
            attribute was made before there was a choice, with pybullet.
        motion_check: ``sampled`` or ``certified`` (see :class:`kgp.collision.CollisionChecker`);
            a file without it was sampled.
    """

    planner: str = "rrtstar"
    time_limit_s: float = 1.0
    simplify: bool = True
    seed: int = 0
    resolution_rad: float = 0.01
    allow_trivial: bool = False
    robot: str = "ur5e"
    checker: str = "fast"
    motion_check: str = "sampled"

    def to_attrs(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_attrs(cls, attrs: dict[str, Any], source: str) -> "OracleSettings":
        values = {}
        for f in fields(cls):
            if f.name == "checker" and f.name not in attrs:
                values[f.name] = "pybullet"  # made before the fast backend existed
                continue
            if f.name == "motion_check" and f.name not in attrs:
                values[f.name] = "sampled"  # made before certified motion checks existed
                continue
            if f.name not in attrs:
                raise FormatError(f"{source}: missing root attribute {f.name!r}")
            raw = attrs[f.name]
            values[f.name] = plain(raw, f.type)
        return cls(**values)

    def check_same(self, other: "OracleSettings", source: str) -> None:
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
