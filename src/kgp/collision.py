"""Collision checking of UR5e configurations and motions.

A :class:`CollisionChecker` answers for one workspace: a configuration is
valid when it lies within the joint limits and no link touches (signed
distance <= 0) a box, the worker's arm, or a link of the arm that is not its
parent or child (less the workspace's allowed pairs; a tool on the flange is one
more link, :mod:`kgp.backends.model`). The base link never moves and rests on its support, so it is
only checked against the arm; a box that cuts into the base is rejected when
the checker is built.

Two backends answer the geometric question (:mod:`kgp.backends`): ``fast``
(the default; exact distances in numba, :mod:`kgp.geometry`) and
``pybullet`` (the reference). This module owns what both share: joint limits,
the states of a motion and their coarse-to-fine order, and the ``checks``
counter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from kgp.backends import BACKENDS, DEFAULT_BACKEND, REGISTRY, backend_class, certified_backends, make_backend
from kgp.backends.bullet import add_box, load_robot
from kgp.errors import InputError, WorkspaceError
from kgp.robot import Robot, get_robot
from kgp.world.workspace import Workspace

__all__ = [
    "BACKENDS", "BASE_PENETRATION_TOLERANCE", "CollisionChecker", "DEFAULT_BACKEND", "DEFAULT_RESOLUTION", "MOTION_CHECKS",
    "WorkspaceStats", "add_box", "check_motion_check", "interpolate", "load_robot", "motion_steps", "workspace_stats",
]

#: Default largest joint step [rad] between checked states along a motion.
DEFAULT_RESOLUTION = 0.01
#: A box may press into the base housing by at most this much [m] (support contact).
BASE_PENETRATION_TOLERANCE = 0.001
#: How motions are checked: at states every ``resolution`` (``sampled``, the default) or proved free
#: by conservative advancement on exact distances (``certified``, fast backend only).
MOTION_CHECKS = ("sampled", "certified")


@cache  # n <= 2 pi / resolution distinct values: a few hundred small arrays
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
    return np.asarray(order, dtype=np.int64)


def check_motion_check(motion_check: str, backend: str) -> str:
    """``motion_check`` if the ``backend`` offers it (``certified``: :attr:`kgp.backends.Backend.certified`),
    else InputError saying what is allowed."""
    if motion_check not in MOTION_CHECKS or (
            motion_check == "certified" and (backend not in REGISTRY or not backend_class(backend).certified)):
        raise InputError(f"motion check {motion_check!r} with the {backend!r} checker; allowed: sampled, "
                         f"or certified with the {' or '.join(certified_backends())} checker")
    return motion_check


def motion_steps(q0: np.ndarray, q1: np.ndarray, resolution: float) -> int:
    """Steps of the straight motion ``q0 -> q1`` so that no joint moves more than ``resolution`` [rad] per step."""
    return max(1, math.ceil(float(np.max(np.abs(q1 - q0))) / resolution - 1e-9))


def interpolate(q0: np.ndarray, q1: np.ndarray, resolution: float = DEFAULT_RESOLUTION) -> np.ndarray:
    """States from ``q0`` to ``q1`` (both included) with every joint step <= ``resolution`` [rad]; (n+1, 6)."""
    q0 = np.asarray(q0, dtype=float)
    q1 = np.asarray(q1, dtype=float)
    n = motion_steps(q0, q1, resolution)
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    states = q0 + t * (q1 - q0)
    states[-1] = q1  # the end itself, bit for bit
    return states


class CollisionChecker:
    """Validity of configurations, motions and paths in one workspace.

    Args:
        workspace: the scene to check against.
        resolution: largest joint step [rad] between checked states of a motion.
        backend: ``fast`` (exact distances, numba; the default) or ``pybullet`` (the reference).
        motion_check: ``sampled`` (states every ``resolution``, coarse to fine) or ``certified``
            (fast backend only): a motion is valid only when conservative advancement proves every
            state of it free: each state's exact distances, over a bound on how fast any point of
            each capsule can move, give the stretch of the motion that cannot touch anything.
            ``checks`` then counts the states evaluated.

    A workspace with a ``human`` section also has the worker's arm (three
    capsules), as a value: a checker sees no arm, and :meth:`with_human` gives
    a view of it that sees the arm at one pose (4, 3) [m] in every check, so
    nothing is set and restored. :meth:`first_invalid_among` checks states
    each against its own pose (an arm in motion). Like the boxes, the arm is
    not checked against the base link, which cannot move out of its way.

    Attributes:
        checks: number of configurations checked so far through this object (a view counts its own).
        human_joints: the arm's pose this checker sees (4, 3) [m], read-only, or None (no arm).
        backend: the backend's name.
    """

    def __init__(self, workspace: Workspace, resolution: float = DEFAULT_RESOLUTION, backend: str = DEFAULT_BACKEND,
                 motion_check: str = "sampled") -> None:
        if not (resolution > 0 and math.isfinite(resolution)):
            raise InputError(f"resolution must be a positive number of radians, got {resolution}")
        self.motion_check = check_motion_check(motion_check, backend)
        self.workspace = workspace
        self.robot: Robot = get_robot(workspace.robot)
        self.resolution = float(resolution)
        self.checks = 0
        self._arm_pose: np.ndarray | None = None  # the arm's pose every check sees: None, or read-only (4, 3) [m]
        self._owner = True  # views share the backend; only the checker that made it closes it
        # plain floats: OMPL asks about one state at a time, and numpy's overhead is most of a fast check
        self._lower, self._upper = [float(v) for v in self.robot.lower], [float(v) for v in self.robot.upper]
        self._shape = (self.robot.dof,)  # one configuration's shape: the robot's joints
        self._steps, self._offsets = np.ones(1, dtype=np.int64), np.zeros(2, dtype=np.int64)
        self._backend = None
        self._backend = make_backend(backend, workspace, self.robot)
        self.backend = self._backend.name
        # a backend's whole-motion kernel (limits and step count inside it: OMPL asks one motion per call,
        # and the checks in Python cost as much as a short motion's states)
        self._limits = np.stack([self.robot.lower, self.robot.upper]).astype(float)
        self._kernels = self._backend.kernels()  # None: the backend has none, its free() answers
        sampled = self._kernels is not None and self.motion_check == "sampled"
        self._motion_kernel = self._kernels.motion_one if sampled else None
        self._batch_kernel = None if self._kernels is None else self._kernels.free_within  # limits checked with the states
        self._state_kernel = None if self._kernels is None else self._kernels.free_one
        try:
            self._check_base()
        except WorkspaceError:
            self.close()
            raise

    @property
    def has_human(self) -> bool:
        """Whether the workspace has the worker's arm (a ``human`` section)."""
        return self.workspace.human is not None

    @property
    def human_joints(self) -> np.ndarray | None:
        """The worker's arm as this checker sees it: joints (4, 3) [m] (read-only), or None for no arm."""
        return self._arm_pose

    def _as_pose(self, joints) -> np.ndarray | None:
        """``joints`` as a read-only (4, 3) float array of its own (None stays None)."""
        if joints is None:
            return None
        if not self.has_human:
            raise WorkspaceError(f"{self.workspace.name} has no human section; there is no arm to put at a pose")
        pose = np.array(joints, dtype=float)
        if pose.shape != (4, 3):
            raise InputError(f"the arm's joints must have shape (4, 3) (shoulder, elbow, wrist, hand) [m], got {pose.shape}")
        pose.setflags(write=False)
        return pose

    def with_human(self, joints) -> CollisionChecker:
        """This checker with the worker's arm at ``joints`` (4, 3) [m] (shoulder, elbow, wrist, hand), or with
        no arm (None): a view that shares the backend (valid while this checker is open) and counts its own
        ``checks`` from 0. Nothing of this checker changes. WorkspaceError for a pose in a workspace without
        a ``human`` section."""
        pose = self._as_pose(joints)
        view = object.__new__(CollisionChecker)
        # everything shared, the motion check's scratch arrays too: a checker and its views, like the
        # pybullet client under them, are used from one thread
        view.__dict__.update(self.__dict__)
        view._owner = False
        view._arm_pose = pose
        view.checks = 0
        return view

    # -- lifecycle -----------------------------------------------------------------
    def close(self) -> None:
        if self._backend is not None and self._owner:
            self._backend.close()

    def __enter__(self) -> CollisionChecker:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort
        if getattr(self, "_backend", None) is not None and getattr(self, "_owner", False):
            self.close()

    def _check_base(self) -> None:
        for name, depth in self._backend.base_depths():
            if depth > BASE_PENETRATION_TOLERANCE:
                raise WorkspaceError(
                    f"{self.workspace.name}: obstacle {name!r} cuts {depth * 1000:.1f} mm into the robot base; "
                    f"at most {BASE_PENETRATION_TOLERANCE * 1000:.0f} mm (the base resting on it) is allowed"
                )

    def warm_up(self) -> CollisionChecker:
        """Load every compiled kernel this checker's backend may call (seconds the first time after an
        install, while numba compiles them; ~0.1 s from its disk cache), so that the first timed query
        does not pay for it. Counts no checks; returns this checker."""
        self._backend.warm_up(self._limits, self.resolution, self.motion_check == "certified")
        return self

    def kernel_scene(self) -> tuple | None:
        """The fast backend's packed scene with the arm at this view's pose (the arguments its kernels take after
        the configurations, :mod:`kgp.geometry.kernels`), for compiled code that checks states and motions as
        this checker does (:mod:`kgp.planner.rrtconnect`); None for a backend without kernels (pybullet) or
        ``certified`` motion checks. Checks made with it are not counted in ``checks`` unless the caller adds them."""
        if self._kernels is None or self.motion_check != "sampled":
            return None
        return self._kernels.packed(self._arm_pose)

    def kernel_levers(self) -> np.ndarray:
        """With :meth:`kernel_scene`: how far [m] any point of each of its capsules can move per radian of each joint,
        (C, dof) (a bound along the kinematic chain), to prove stretches of a motion free."""
        if self._kernels is None:
            raise InputError(f"the {self.backend} checker has no compiled kernels; their levers need the fast checker")
        return self._kernels.levers()

    # -- single configurations ---------------------------------------------------
    def _within(self, q: np.ndarray) -> bool:
        """Within the (finite) joint limits; NaN fails every comparison, so it is outside."""
        return q.shape == self._shape and all(lo <= v <= hi for v, lo, hi in zip(q.tolist(), self._lower, self._upper))

    def is_valid(self, q) -> bool:
        """Whether ``q`` [rad] (6,) is within the joint limits and collision-free."""
        if self._state_kernel is not None:
            q = np.ascontiguousarray(q, dtype=float)
            if q.shape != self._shape:
                return False
            answer = self._state_kernel(q, self._limits, self._arm_pose)
            self.checks += answer != 0
            return answer > 0
        q = np.asarray(q, dtype=float)
        if not self._within(q):
            return False
        self.checks += 1
        return bool(self._backend.free(q[None], self._arm_pose)[0])

    def first_invalid_among(self, qs, poses) -> int | None:
        """Index of the first of ``qs`` (M, 6) [rad] that is invalid with the arm at its own pose, ``poses``
        (M, 4, 3) [m] (the arm in motion: ``poses[i]`` where it is when the robot is at ``qs[i]``); None if
        every one is valid. Checked in order, up to the first invalid one, each as :meth:`is_valid` would."""
        qs = np.asarray(qs, dtype=float).reshape(-1, self.robot.dof)
        poses = np.asarray(poses, dtype=float)
        if poses.shape != (len(qs), 4, 3):
            raise InputError(f"one arm pose (4, 3) per configuration: {len(qs)} configurations, poses of shape {poses.shape}")
        if len(qs) and not self.has_human:
            raise WorkspaceError(f"{self.workspace.name} has no human section; there is no arm to put at a pose")
        for i, (q, pose) in enumerate(zip(qs, poses)):  # a writable row: the backend does not keep its shapes
            if not self._within(q):
                return i
            self.checks += 1
            if not self._backend.free(q[None], pose)[0]:
                return i
        return None

    def is_valid_batch(self, qs) -> np.ndarray:
        """:meth:`is_valid` for each row of ``qs`` (B, 6); returns (B,) bool."""
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        if self._batch_kernel is not None and qs.ndim == 2 and qs.shape[1] == self.robot.dof:
            ok, checked = self._batch_kernel(qs, self._limits, self._arm_pose)
            self.checks += checked
            return ok
        ok = np.all(np.isfinite(qs), axis=-1) & self.robot.within_limits(qs)
        inside = np.flatnonzero(ok)
        if len(inside):
            self.checks += len(inside)
            ok[inside] = self._backend.free(qs[inside], self._arm_pose)
        return ok

    def contacts(self, q) -> list[tuple[str, str, float]]:
        """What ``q`` touches: (robot link, other link or obstacle name, signed distance [m])."""
        return self._backend.contacts(np.asarray(q, dtype=float), self._arm_pose)

    # -- motions and paths ---------------------------------------------------------
    def is_motion_valid(self, q0, q1) -> bool:
        """Whether the straight joint-space motion from ``q0`` to ``q1`` is valid.

        States are checked every ``resolution`` [rad] of the largest joint
        change, coarse to fine; ``q0`` itself is assumed valid (as OMPL does).
        """
        q0 = np.ascontiguousarray(q0, dtype=float)
        q1 = np.ascontiguousarray(q1, dtype=float)
        if q0.shape != self._shape or q1.shape != self._shape:
            return False
        if self._motion_kernel is not None:
            count = self._motion_kernel(q0, q1, self._limits, self.resolution, self._arm_pose)
            self.checks += abs(count)
            return count > 0
        a, b = q0.tolist(), q1.tolist()
        lower, upper = self._lower, self._upper
        if not all(lower[i] <= a[i] <= upper[i] and lower[i] <= b[i] <= upper[i] for i in range(len(a))):
            return False  # NaN fails every comparison
        if self.motion_check == "certified":
            ok, counts = self._backend.motions_certified(q0[None], q1[None], self._arm_pose)
            self.checks += int(counts[0])
            return bool(ok[0])
        # the largest joint change in plain floats: the same IEEE arithmetic as motion_steps, without numpy's overhead
        largest = max(abs(y - x) for x, y in zip(a, b))
        n = max(1, math.ceil(largest / self.resolution - 1e-9))
        self._steps[0] = self._offsets[1] = n
        ok, counts = self._backend.motions_free(q0[None], q1[None], self._steps, _bisection_order(n), self._offsets, self._arm_pose)
        self.checks += int(counts[0])
        return bool(ok[0])

    def is_motion_valid_batch(self, q0s, q1s) -> np.ndarray:
        """:meth:`is_motion_valid` for each pair of rows (M, 6), all motions in one backend call; (M,) bool."""
        q0s = np.atleast_2d(np.asarray(q0s, dtype=float))
        q1s = np.atleast_2d(np.asarray(q1s, dtype=float))
        ok = (np.all(np.isfinite(q0s), axis=-1) & np.all(np.isfinite(q1s), axis=-1)
              & self.robot.within_limits(q0s) & self.robot.within_limits(q1s))
        chosen = np.flatnonzero(ok)
        if len(chosen) and self.motion_check == "certified":
            free, counts = self._backend.motions_certified(q0s[chosen], q1s[chosen], self._arm_pose)
            self.checks += int(counts.sum())
            ok[chosen] = free
        elif len(chosen):
            a, b = q0s[chosen], q1s[chosen]
            steps = np.maximum(1, np.ceil(np.max(np.abs(b - a), axis=-1) / self.resolution - 1e-9)).astype(np.int64)
            orders = np.concatenate([_bisection_order(int(n)) for n in steps])
            offsets = np.concatenate([[0], np.cumsum(steps)])
            free, counts = self._backend.motions_free(a, b, steps, orders, offsets, self._arm_pose)
            self.checks += int(counts.sum())
            ok[chosen] = free
        return ok

    def first_invalid_segment(self, path) -> int | None:
        """Index ``i`` of the first segment ``path[i] -> path[i+1]`` that is invalid, ``-1``
        if the first state is invalid, or ``None`` if the whole path is valid."""
        path = np.atleast_2d(np.asarray(path, dtype=float))
        if path.shape[-1] != self.robot.dof or len(path) == 0 or not self.is_valid(path[0]):
            return -1
        if len(path) == 1:
            return None
        bad = np.flatnonzero(~self.is_motion_valid_batch(path[:-1], path[1:]))
        return int(bad[0]) if len(bad) else None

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
    trivial = int(checker.is_motion_valid_batch(free[0 : 2 * count : 2], free[1 : 2 * count : 2]).sum()) if count else 0
    return WorkspaceStats(
        free_fraction=float(ok.mean()),
        nontrivial_fraction=float(1.0 - trivial / count) if count else float("nan"),
        configurations=configurations,
        pairs=count,
    )
