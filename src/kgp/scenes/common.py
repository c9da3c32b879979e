"""What the scene families share: the robot's mount, a scene's own frame, and task regions the arm can reach.

Every family is robot-relative: the base stands at the world origin, its top face the plane
z = 0; a family places its unit in front of the base (+x, within a seeded azimuth), turned to
face it. The stow configuration :data:`kgp.world.regions.STOW` (upper arm up, forearm back over -x)
stays clear because nothing but the mount comes within :data:`KEEP_OUT` of the base axis.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.robot.ik import ik
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.world.obstacles import Box, Obstacle
from kgp.world.regions import TaskRegion
from kgp.world.workspace import Workspace

#: Mount kinds: ``table`` (the base bolted to a 1.4 x 1.6 m table top, today's cell) or
#: ``pedestal`` (a 0.25 m square column from the floor to the base).
#: The robot every family is sized for (mounts, reach, keep-out distances: the UR5e's); its workspaces name it.
SCENE_ROBOT = "ur5e"
MOUNT_KINDS = ("table", "pedestal")
#: Heights [m] of the base above the floor a seeded mount draws from.
MOUNT_HEIGHTS = (0.5, 0.9)
#: No obstacle but the mount comes nearer than this to the base axis [m] (the stow pose's room).
KEEP_OUT = 0.3


@dataclass(frozen=True)
class Mount:
    """How the robot stands: on a ``table`` or a ``pedestal``, its base ``height`` [m] above the floor."""

    kind: str = "pedestal"
    height: float = 0.75

    def __post_init__(self) -> None:
        if self.kind not in MOUNT_KINDS:
            raise InputError(f"unknown mount {self.kind!r}; allowed: {', '.join(MOUNT_KINDS)}")
        if not (isinstance(self.height, (int, float)) and 0.1 <= self.height <= 2.0):
            raise InputError(f"the mount height must be in [0.1, 2] m, got {self.height!r}")
        object.__setattr__(self, "height", float(self.height))

    @classmethod
    def parse(cls, text: str) -> Mount:
        """``table``, ``pedestal``, ``table:H`` or ``pedestal:H`` (H: base above the floor [m])."""
        kind, _, height = str(text).partition(":")
        if not height:
            return cls(kind)
        try:
            value = float(height)
        except ValueError:
            raise InputError(f"--mount must be KIND or KIND:HEIGHT (e.g. pedestal:0.8), got {text!r}") from None
        return cls(kind, value)

    @classmethod
    def draw(cls, rng: np.random.Generator, kinds: tuple[str, ...] = MOUNT_KINDS) -> Mount:
        return cls(kinds[int(rng.integers(len(kinds)))], round(float(rng.uniform(*MOUNT_HEIGHTS)), 3))

    @property
    def ground(self) -> float:
        """Where a unit standing next to the robot stands [m]: the table top (0) or the floor."""
        return 0.0 if self.kind == "table" else -self.height

    def obstacles(self) -> list[Obstacle]:
        """The mount and the floor below it."""
        floor = Box("floor", (0.0, 0.0, round(-self.height - 0.025, 4)), (3.0, 3.0, 0.05))
        if self.kind == "table":
            return [Box("table", (0.55, 0.0, -0.03), (1.4, 1.6, 0.06)), floor]
        return [Box("pedestal", (0.0, 0.0, round(-self.height / 2, 4)), (0.25, 0.25, self.height)), floor]


@dataclass(frozen=True)
class Frame:
    """A unit's own frame: ``origin`` [m] on the floor plane below its robot-facing edge, x away from the
    robot, z up, turned by ``yaw`` [rad] about the world z."""

    origin: tuple[float, float, float]
    yaw: float

    @classmethod
    def facing(cls, distance: float, azimuth: float, turn: float, z: float = 0.0) -> Frame:
        """``distance`` [m] from the base at ``azimuth`` [rad], facing the base, then turned by ``turn`` [rad]."""
        return cls((distance * math.cos(azimuth), distance * math.sin(azimuth), z), azimuth + turn)

    def point(self, local) -> tuple[float, float, float]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x, y, z = local
        ox, oy, oz = self.origin
        return (round(ox + c * x - s * y, 4), round(oy + s * x + c * y, 4), round(oz + z, 4))

    def direction(self, local) -> tuple[float, float, float]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x, y, z = local
        return (c * x - s * y, s * x + c * y, z)

    def box(self, name: str, center, size) -> Box:
        """A box given in this frame (centre, full extents along the frame's axes) [m]."""
        return Box(name, self.point(center), tuple(round(float(v), 4) for v in size), (0.0, 0.0, round(self.yaw, 4)))

    def region(self, name: str, lo, hi, approach, tilt: float = 0.35) -> TaskRegion:
        """The task region between the local corners ``lo`` and ``hi`` [m]; ``approach`` in this frame."""
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        size = np.maximum(hi - lo, 0.005)
        return TaskRegion(name, self.point((lo + hi) / 2), tuple(round(float(v), 4) for v in size),
                          self.direction(approach), round(self.yaw, 4), tilt)


def with_reachable_tasks(workspace: Workspace, rng: np.random.Generator, tries: int = 40, share: float = 0.1) -> Workspace | None:
    """``workspace`` with only the task regions where at least ``share`` of ``tries`` sampled tool poses have an IK
    solution within the joint limits that is collision-free *and* reachable (in the largest free component of a
    roadmap of the oracle's size, ``RoadmapConfig()``, seed 0: the oracle's own at its default seed); None if no region is left (the
    template draws again). Without the component test a region whose solutions all lie in a pocket no motion
    reaches (seen for a cage) passed, and ``kgp oracle --queries task`` then stopped on that scene."""
    with CollisionChecker(workspace) as checker:
        robot = checker.robot
        roadmap = Roadmap(checker, RoadmapConfig(seed=0))
        kept = []
        for region in workspace.tasks:
            hits = 0
            for _ in range(tries):
                solutions = ik(region.sample_pose(rng, workspace.base), robot)
                hits += any(roadmap.reachable(q) for q in solutions)
            if hits >= share * tries:
                kept.append(region)
    return dataclasses.replace(workspace, tasks=tuple(kept)) if kept else None


def within(low: float, high: float, rng: np.random.Generator, digits: int = 3) -> float:
    """A uniform draw in [low, high], rounded."""
    return round(float(rng.uniform(low, high)), digits)


def resolved_mount(mount: Mount | str | None, rng: np.random.Generator, kinds: tuple[str, ...] = MOUNT_KINDS) -> Mount:
    """``mount`` as a value; None draws one (its kind among ``kinds``) from ``rng``, always, so the rest of a
    template's draws do not depend on whether a mount was given."""
    drawn = Mount.draw(rng, kinds)
    if mount is None:
        return drawn
    return mount if isinstance(mount, Mount) else Mount.parse(mount)
