"""Collision checking of UR5e configurations and motions with pybullet.

A :class:`CollisionChecker` owns one pybullet DIRECT client holding the robot
(capsules, self-collision between non-adjacent links) and the workspace's
boxes. A configuration is valid when it lies within the joint limits and no
link touches (signed distance <= 0) a box or a non-adjacent link. The base
link never moves and rests on its support, so it is only checked against the
arm; a box that cuts into the base is rejected when the checker is built.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from kgp._quiet import import_pybullet, quiet
from kgp.errors import WorkspaceError
from kgp.robot import Robot, get_robot
from kgp.workspace import Box, Workspace

#: Default largest joint step [rad] between checked states along a motion.
DEFAULT_RESOLUTION = 0.01
#: A box may press into the base housing by at most this much [m] (support contact).
BASE_PENETRATION_TOLERANCE = 0.001


def _quaternion(rpy) -> tuple[float, float, float, float]:
    p = import_pybullet()
    return tuple(p.getQuaternionFromEuler(list(rpy)))


def add_box(client: int, box: Box, rgba=None) -> int:
    """Create a static box body in ``client``; with ``rgba`` it also gets a visual."""
    p = import_pybullet()
    half = [s / 2 for s in box.size]
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    visual = -1
    if rgba is not None:
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=list(rgba), physicsClientId=client)
    return p.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=shape,
        baseVisualShapeIndex=visual,
        basePosition=list(box.center),
        baseOrientation=_quaternion(box.rpy),
        physicsClientId=client,
    )


def load_robot(client: int, robot: Robot, base) -> int:
    """Load the robot's URDF (fixed base, self-collision except parent/child) into ``client``."""
    p = import_pybullet()
    flags = p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
    with quiet(1):
        return p.loadURDF(
            str(robot.urdf_path), basePosition=list(base), useFixedBase=True, flags=flags, physicsClientId=client
        )


@lru_cache(maxsize=None)  # n <= 2 pi / resolution distinct values: a few hundred small arrays
def _bisection_order(n: int) -> np.ndarray:
    """Indices 1..n ordered coarse-to-fine (n first, then midpoints), to find collisions early."""
    order = [n]
    seen = {0, n}
    intervals = [(0, n)]
    while intervals:
        nxt = []
        for lo, hi in intervals:
            if hi - lo < 2:
                continue
            mid = (lo + hi) // 2
            if mid not in seen:
                order.append(mid)
                seen.add(mid)
            nxt.append((lo, mid))
            nxt.append((mid, hi))
        intervals = nxt
    order.extend(i for i in range(1, n) if i not in seen)
    return np.asarray(order, dtype=int)


def interpolate(q0: np.ndarray, q1: np.ndarray, resolution: float = DEFAULT_RESOLUTION) -> np.ndarray:
    """States from ``q0`` to ``q1`` (both included) with every joint step <= ``resolution`` [rad]; (n+1, 6)."""
    q0 = np.asarray(q0, dtype=float)
    q1 = np.asarray(q1, dtype=float)
    n = max(1, math.ceil(float(np.max(np.abs(q1 - q0))) / resolution - 1e-9))
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    states = q0 + t * (q1 - q0)
    states[-1] = q1  # the end itself, bit for bit
    return states


class CollisionChecker:
    """Validity of configurations, motions and paths in one workspace.

    Args:
        workspace: the scene to check against.
        resolution: largest joint step [rad] between checked states of a motion.

    A workspace with a ``human`` section also gets the worker's arm (three
    capsules). It starts parked out of reach; :meth:`set_human` moves it to a
    pose (4, 3) [m], after which every check includes it. Like the boxes, the
    arm is not checked against the base link, which cannot move out of its way.

    Attributes:
        checks: number of configurations checked so far (each costs one pybullet query).
        human_joints: the arm's current pose (4, 3) [m], or None while parked / absent.
    """

    def __init__(self, workspace: Workspace, resolution: float = DEFAULT_RESOLUTION) -> None:
        if not (resolution > 0 and math.isfinite(resolution)):
            raise ValueError(f"resolution must be a positive number of radians, got {resolution}")
        self.workspace = workspace
        self.robot: Robot = get_robot(workspace.robot)
        self.resolution = float(resolution)
        self.checks = 0
        self._p = import_pybullet()
        self._client = self._p.connect(self._p.DIRECT)
        self._robot_id = load_robot(self._client, self.robot, workspace.base)
        self._box_ids = [add_box(self._client, box) for box in workspace.obstacles]
        self._joints = list(range(self.robot.dof))
        self._check_base()
        self._arm_ids: tuple[int, ...] = ()
        self.human_joints: np.ndarray | None = None
        if workspace.human is not None:
            from kgp.human import add_arm

            self._arm_ids = add_arm(self._client, workspace.human, joints=self._parked_arm())
        for body in (*self._box_ids, *self._arm_ids):
            self._p.setCollisionFilterPair(self._robot_id, body, -1, -1, 0, physicsClientId=self._client)

    def _parked_arm(self) -> np.ndarray:
        """A pose of the arm far below the cell, where nothing can touch it."""
        arm = self.workspace.human
        return np.asarray(arm.shoulder) + np.array([0.0, 0.0, -100.0]) - np.outer([0.0, *np.cumsum(arm.lengths)], [0.0, 0.0, 1.0])

    def set_human(self, joints) -> None:
        """Put the worker's arm at ``joints`` (4, 3) [m] (shoulder, elbow, wrist, hand), or park it (None)."""
        if not self._arm_ids:
            raise WorkspaceError(f"{self.workspace.name} has no human section; there is no arm to move")
        from kgp.human import set_arm_pose

        if joints is None:
            set_arm_pose(self._client, self._arm_ids, self._parked_arm())
            self.human_joints = None
        else:
            joints = np.asarray(joints, dtype=float)
            set_arm_pose(self._client, self._arm_ids, joints)
            self.human_joints = joints

    # -- lifecycle -----------------------------------------------------------------
    def close(self) -> None:
        if self._client is not None:
            try:
                self._p.disconnect(physicsClientId=self._client)
            except Exception:  # noqa: BLE001 - already gone at interpreter exit
                pass
            self._client = None

    def __enter__(self) -> "CollisionChecker":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort
        self.close()

    def _check_base(self) -> None:
        for box, body in zip(self.workspace.obstacles, self._box_ids):
            points = self._p.getClosestPoints(
                self._robot_id, body, distance=0.0, linkIndexA=-1, physicsClientId=self._client
            )
            depth = min((pt[8] for pt in points), default=0.0)
            if depth < -BASE_PENETRATION_TOLERANCE:
                raise WorkspaceError(
                    f"{self.workspace.name}: obstacle {box.name!r} cuts {-depth * 1000:.1f} mm into the robot base; "
                    f"at most {BASE_PENETRATION_TOLERANCE * 1000:.0f} mm (the base resting on it) is allowed"
                )

    # -- single configurations ---------------------------------------------------
    def _set(self, q: np.ndarray) -> None:
        self._p.resetJointStatesMultiDof(self._robot_id, self._joints, [[v] for v in q.tolist()], physicsClientId=self._client)

    def _collision_free(self, q: np.ndarray) -> bool:
        self.checks += 1
        self._set(q)
        self._p.performCollisionDetection(physicsClientId=self._client)
        for point in self._p.getContactPoints(bodyA=self._robot_id, physicsClientId=self._client):
            if point[8] <= 0.0:
                return False
        return True

    def is_valid(self, q) -> bool:
        """Whether ``q`` [rad] (6,) is within the joint limits and collision-free."""
        q = np.asarray(q, dtype=float)
        if q.shape != (6,) or not np.all(np.isfinite(q)) or not self.robot.within_limits(q):
            return False
        return self._collision_free(q)

    def is_valid_batch(self, qs) -> np.ndarray:
        """:meth:`is_valid` for each row of ``qs`` (B, 6); returns (B,) bool."""
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        ok = np.all(np.isfinite(qs), axis=-1) & self.robot.within_limits(qs)
        for i in np.flatnonzero(ok):
            ok[i] = self._collision_free(qs[i])
        return ok

    def contacts(self, q) -> list[tuple[str, str, float]]:
        """What ``q`` touches: (robot link, other link or obstacle name, signed distance [m])."""
        from kgp.robot import LINK_NAMES

        self._set(np.asarray(q, dtype=float))
        self._p.performCollisionDetection(physicsClientId=self._client)
        names = {body: box.name for body, box in zip(self._box_ids, self.workspace.obstacles)}
        out = []
        for point in self._p.getContactPoints(bodyA=self._robot_id, physicsClientId=self._client):
            if point[8] <= 0.0:
                other = LINK_NAMES[point[4] + 1] if point[2] == self._robot_id else names.get(point[2], "?")
                out.append((LINK_NAMES[point[3] + 1], other, float(point[8])))
        return out

    # -- motions and paths ---------------------------------------------------------
    def is_motion_valid(self, q0, q1) -> bool:
        """Whether the straight joint-space motion from ``q0`` to ``q1`` is valid.

        States are checked every ``resolution`` [rad] of the largest joint
        change, coarse to fine; ``q0`` itself is assumed valid (as OMPL does).
        """
        states = interpolate(q0, q1, self.resolution)
        if not (self.robot.within_limits(states[0]) and self.robot.within_limits(states[-1])):
            return False
        for index in _bisection_order(len(states) - 1):
            if not self._collision_free(states[index]):
                return False
        return True

    def is_motion_valid_batch(self, q0s, q1s) -> np.ndarray:
        """:meth:`is_motion_valid` for each pair of rows; returns (B,) bool."""
        q0s = np.atleast_2d(q0s)
        q1s = np.atleast_2d(q1s)
        return np.fromiter((self.is_motion_valid(a, b) for a, b in zip(q0s, q1s)), dtype=bool, count=len(q0s))

    def first_invalid_segment(self, path) -> int | None:
        """Index ``i`` of the first segment ``path[i] -> path[i+1]`` that is invalid, ``-1``
        if the first state is invalid, or ``None`` if the whole path is valid."""
        path = np.atleast_2d(np.asarray(path, dtype=float))
        if path.shape[-1] != 6 or len(path) == 0 or not self.is_valid(path[0]):
            return -1
        for i in range(len(path) - 1):
            if not self.is_motion_valid(path[i], path[i + 1]):
                return i
        return None

    def is_path_valid(self, path) -> bool:
        """Whether every state and every straight segment of ``path`` (N, 6) is valid."""
        return self.first_invalid_segment(path) is None

    def free_fraction(self, n: int, rng: np.random.Generator) -> float:
        """Fraction of ``n`` uniform configurations within the limits that are valid."""
        return float(np.mean(self.is_valid_batch(self.robot.sample(rng, n))))


@dataclass(frozen=True)
class WorkspaceStats:
    """How hard a workspace is, from seeded uniform samples.

    Attributes:
        free_fraction: share of uniform configurations (within limits) that are valid.
        nontrivial_fraction: share of random valid start/goal pairs whose straight
            joint-space motion is NOT valid.
        configurations: number of configurations sampled.
        pairs: number of valid pairs tried.
    """

    free_fraction: float
    nontrivial_fraction: float
    configurations: int
    pairs: int


def workspace_stats(checker: CollisionChecker, rng: np.random.Generator, configurations: int = 2000, pairs: int = 200) -> WorkspaceStats:
    """Sample ``configurations`` uniform states and up to ``pairs`` valid pairs of them."""
    qs = checker.robot.sample(rng, configurations)
    ok = checker.is_valid_batch(qs)
    free = qs[ok]
    count = min(pairs, len(free) // 2)
    trivial = sum(checker.is_motion_valid(free[2 * i], free[2 * i + 1]) for i in range(count))
    return WorkspaceStats(
        free_fraction=float(ok.mean()),
        nontrivial_fraction=float(1.0 - trivial / count) if count else float("nan"),
        configurations=configurations,
        pairs=count,
    )
