"""Task regions: where a scene's work happens (inside a shelf level, in a bin, on or under a
table), and from which side a gripper comes in.

A template publishes them with its workspace (``tasks:`` of a kgp-workspace/3 file,
docs/formats.md); task-like queries (:mod:`kgp.sampling.task_queries`) put the flange at poses sampled
from them and solve the arm's inverse kinematics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kgp.errors import WorkspaceError, shown
from kgp.world.obstacles import MAX_COORDINATE_M, check_name, three_numbers
from kgp.world.rotations import rpy_matrix

#: Keys of one ``tasks:`` entry (all required but ``tilt``).
TASK_KEYS = ("name", "center", "size", "yaw", "approach", "tilt")
TASK_REQUIRED = ("name", "center", "size", "approach")
#: The arm's stow configuration [rad] task-like queries start from (perturbed): the upper arm
#: upright, the forearm back over -x, the wrist down; templates keep it free.
STOW = (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)
#: Default largest angle [rad] between the tool axis and ``approach`` (20 degrees).
DEFAULT_TILT = 0.35


@dataclass(frozen=True)
class TaskRegion:
    """An upright box the flange (tool0's origin) is placed in, and the gripper's approach.

    Attributes:
        name: identifier (the name rule of obstacles).
        center: box centre in the world frame [m], (3,).
        size: full extents along the box's own x, y, z [m], (3,), all > 0.
        yaw: the box's turn about the world z axis [rad].
        approach: the direction tool0's z axis points in, world frame, (3,), stored as a unit
            vector: down ``(0, 0, -1)`` into a bin, horizontal into a shelf level.
        tilt: the largest angle [rad] between the sampled tool axis and ``approach``, in [0, pi/2].
    """

    name: str
    center: tuple[float, float, float]
    size: tuple[float, float, float]
    approach: tuple[float, float, float]
    yaw: float = 0.0
    tilt: float = DEFAULT_TILT

    def __post_init__(self) -> None:
        check_name(self.name, "a task region's name")
        center = three_numbers(self.center, f"task {self.name!r}: center")
        if max(abs(v) for v in center) > MAX_COORDINATE_M:
            raise WorkspaceError(f"task {self.name!r}: center must be within {MAX_COORDINATE_M:g} m, got {shown(list(center))}")
        size = three_numbers(self.size, f"task {self.name!r}: size")
        if not all(0.0 < v <= 10.0 for v in size):
            raise WorkspaceError(f"task {self.name!r}: size must be 3 numbers in (0, 10] m, got {shown(list(size))}")
        approach = np.asarray(three_numbers(self.approach, f"task {self.name!r}: approach"))
        length = float(np.linalg.norm(approach))
        if length < 1e-6:
            raise WorkspaceError(f"task {self.name!r}: approach must be a non-zero direction, got {shown(list(approach))}")
        for label in ("yaw", "tilt"):
            value = getattr(self, label)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise WorkspaceError(f"task {self.name!r}: {label} must be a finite number [rad], got {shown(value)}")
        if not 0.0 <= self.tilt <= math.pi / 2:
            raise WorkspaceError(f"task {self.name!r}: tilt must be in [0, pi/2] rad, got {self.tilt!r}")
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "approach", tuple(round(float(v), 6) for v in approach / length))
        object.__setattr__(self, "yaw", float(self.yaw))
        object.__setattr__(self, "tilt", float(self.tilt))

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "center": list(self.center), "size": list(self.size), "yaw": self.yaw,
                "approach": list(self.approach), "tilt": self.tilt}

    @classmethod
    def from_dict(cls, raw: Any, label: str) -> TaskRegion:
        if not isinstance(raw, dict):
            raise WorkspaceError(f"{label} must be a mapping with keys {', '.join(TASK_KEYS)}")
        unknown = sorted(set(raw) - set(TASK_KEYS), key=str)
        if unknown:
            raise WorkspaceError(f"{label}: unknown key(s) {shown(unknown)}; allowed: {', '.join(TASK_KEYS)}")
        missing = [key for key in TASK_REQUIRED if key not in raw]
        if missing:
            raise WorkspaceError(f"{label}: missing key(s) {', '.join(missing)}")
        return cls(raw["name"], raw["center"], raw["size"], raw["approach"], raw.get("yaw", 0.0), raw.get("tilt", DEFAULT_TILT))

    def sample_position(self, rng: np.random.Generator) -> np.ndarray:
        """A uniform point of the region [m], world frame, (3,)."""
        local = (rng.random(3) - 0.5) * np.asarray(self.size)
        return np.asarray(self.center) + rpy_matrix((0.0, 0.0, self.yaw)) @ local

    def sample_rotation(self, rng: np.random.Generator) -> np.ndarray:
        """A tool orientation (3, 3), world frame: z within ``tilt`` of ``approach``, any turn about it."""
        axis = np.asarray(self.approach)
        helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        u = np.cross(axis, helper)
        u /= np.linalg.norm(u)
        v = np.cross(axis, u)
        # uniform on the spherical cap of half-angle tilt
        cos_t = 1.0 - rng.random() * (1.0 - math.cos(self.tilt))
        sin_t = math.sqrt(max(0.0, 1.0 - cos_t * cos_t))
        phi = rng.uniform(-math.pi, math.pi)
        z = cos_t * axis + sin_t * (math.cos(phi) * u + math.sin(phi) * v)
        turn = rng.uniform(-math.pi, math.pi)
        x0 = np.cross(z, helper if abs(z @ helper) < 0.9 else np.cross(z, u))
        x0 /= np.linalg.norm(x0)
        y0 = np.cross(z, x0)
        x = math.cos(turn) * x0 + math.sin(turn) * y0
        return np.column_stack([x, np.cross(z, x), z])

    def sample_pose(self, rng: np.random.Generator, base=(0.0, 0.0, 0.0)) -> np.ndarray:
        """A tool0 pose (4, 4) in the robot's base frame (world minus ``base`` [m]; the base is not turned)."""
        pose = np.eye(4)
        pose[:3, :3] = self.sample_rotation(rng)
        pose[:3, 3] = self.sample_position(rng) - np.asarray(base, dtype=float)
        return pose
