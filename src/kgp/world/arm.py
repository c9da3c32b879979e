"""The worker's arm as a value: where the shoulder stands, segment lengths, capsule radii.

It stands alone (numbers in, validated, out) so that a workspace can hold one without
importing the motion, synthesis and pybullet code of :mod:`kgp.human`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from kgp.errors import WorkspaceError

#: Joint order of every (4, 3) array.
JOINTS = ("shoulder", "elbow", "wrist", "hand")
#: Segment names, in capsule order; segment ``i`` joins joints ``i`` and ``i + 1``.
SEGMENTS = ("upper_arm", "forearm", "hand")
#: Allowed segment lengths and capsule radii [m] (an adult's arm lies well inside).
LENGTH_RANGE = (0.05, 1.0)
RADIUS_RANGE = (0.005, 0.15)
SIDES = ("right", "left")


@dataclass(frozen=True)
class HumanArm:
    """A worker's arm: where the shoulder stands, segment lengths and capsule radii.

    Attributes:
        shoulder: shoulder joint in the world frame [m], (3,); the arm's fixed base.
        upper_arm: shoulder -> elbow length [m].
        forearm: elbow -> wrist length [m].
        hand: wrist -> hand tip length [m].
        radii: capsule radii of upper arm, forearm, hand [m], (3,).
        side: ``right`` or ``left`` arm; the elbow swivels outward, to that side.
        motion: optional motion CSV (a path; a workspace file resolves it against its folder).
    """

    shoulder: tuple[float, float, float]
    upper_arm: float = 0.30
    forearm: float = 0.27
    hand: float = 0.19
    radii: tuple[float, float, float] = (0.05, 0.04, 0.045)
    side: str = "right"
    motion: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "shoulder", _vector(self.shoulder, "human.shoulder", "a list of 3 finite numbers [m]"))
        for name in SEGMENTS:
            object.__setattr__(self, name, _length(getattr(self, name), f"human.{name}"))
        radii = _vector(self.radii, "human.radii", f"a list of 3 numbers in [{RADIUS_RANGE[0]}, {RADIUS_RANGE[1]}] m")
        if not all(RADIUS_RANGE[0] <= r <= RADIUS_RANGE[1] for r in radii):
            raise WorkspaceError(f"human.radii must be 3 numbers in [{RADIUS_RANGE[0]}, {RADIUS_RANGE[1]}] m, got {list(radii)}")
        object.__setattr__(self, "radii", radii)
        if self.side not in SIDES:
            raise WorkspaceError(f"human.side must be one of {', '.join(SIDES)}, got {self.side!r}")
        if self.motion is not None:
            if isinstance(self.motion, os.PathLike):
                object.__setattr__(self, "motion", os.fspath(self.motion))
            if not isinstance(self.motion, str) or not self.motion:
                raise WorkspaceError(f"human.motion must be a path to a motion CSV, got {self.motion!r}")

    @property
    def lengths(self) -> np.ndarray:
        """Segment lengths [m] (3,): upper arm, forearm, hand."""
        return np.array([self.upper_arm, self.forearm, self.hand])

    @property
    def reach(self) -> float:
        """Shoulder to hand tip, arm straight [m]."""
        return self.upper_arm + self.forearm + self.hand

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "shoulder": list(self.shoulder),
            "upper_arm": self.upper_arm,
            "forearm": self.forearm,
            "hand": self.hand,
            "radii": list(self.radii),
            "side": self.side,
        }
        if self.motion is not None:
            out["motion"] = self.motion
        return out


def _vector(value: Any, label: str, allowed: str) -> tuple[float, float, float]:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        raise WorkspaceError(f"{label} must be {allowed}, got {value!r}")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(float(v)):
            raise WorkspaceError(f"{label} must be {allowed}, got {value!r}")
        out.append(float(v))
    return (out[0], out[1], out[2])


def _length(value: Any, label: str) -> float:
    lo, hi = LENGTH_RANGE
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or not lo <= float(value) <= hi:
        raise WorkspaceError(f"{label} must be a length in [{lo}, {hi}] m, got {value!r}")
    return float(value)
