"""Plausible worker motions, since no recordings come with kgp.

:func:`synthesize_motion` makes minimum-jerk reaches of the hand between targets
over the table and into the robot's space, pauses between them, the elbow from
two-link inverse kinematics with a swivel angle that keeps it below the
shoulder-hand line and a little outward (:mod:`kgp.human.poses`).
:func:`default_arm` places a worker where a workspace has none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from kgp.errors import MotionError
from kgp.human.motion import HumanMotion
from kgp.human.poses import arm_poses, facing_direction, minimum_jerk
from kgp.robot import get_robot
from kgp.world.arm import HumanArm

if TYPE_CHECKING:
    from kgp.world.workspace import Workspace

#: Lowest sample rate the synthesiser writes [Hz]: a 1 m/s reach moves <= 3.3 cm per sample.
MIN_RATE = 30.0
#: Largest speeds [m/s] of the synthesised joints: the elbow and the wrist (the ends of the upper arm's
#: and the forearm's axes) within the body's speed and the hand tip within the hand's, ISO/TS 15066's
#: values via ISO 13855 that the bounded prediction assumes (:class:`kgp.simulate.SimulationConfig`'s
#: ``body_speed_m_s``, ``hand_speed_m_s``); a reach that would be faster is made slower.
BODY_SPEED_M_S, HAND_SPEED_M_S = 1.6, 2.0
#: Fraction of those speeds a reach keeps to: the joints are interpolated linearly between samples,
#: which moves the capsules' axis ends a little off the joints.
SPEED_MARGIN = 0.95


def table_top(workspace: Workspace) -> float:
    """Height of the table top [m]: the top of the obstacle called ``table``, else 0 (kgp's cell)."""
    for box in workspace.obstacles:
        if box.name == "table":
            return float(box.corners()[:, 2].max())
    return 0.0


def default_arm(workspace: Workspace) -> HumanArm:
    """A worker standing at a side edge of the table, where the hand reaches the robot's space best.

    Candidates stand at either side edge (0.05 m outside it, the torso at
    the table), level with the robot's base or up to 0.6 m in front of it,
    the shoulder 0.45 m above the table top (a standing adult at a 0.9 m
    bench). Each is scored by how many of a fixed set of points near the
    robot's shoulder-pan axis its hand reaches with the arm clear of the
    table and the objects; the best wins (the first, on a tie). A pure
    function of the workspace.
    """
    base = np.asarray(workspace.base, dtype=float)
    top = table_top(workspace)
    y_edges = (base[1] - 0.8, base[1] + 0.8)
    for box in workspace.obstacles:
        if box.name == "table":
            corners = box.corners()
            y_edges = (float(corners[:, 1].min()), float(corners[:, 1].max()))
    surroundings = _Surroundings.of(workspace)
    rng = np.random.default_rng(0)
    best, best_score = None, -1
    for y in (y_edges[0] - 0.05, y_edges[1] + 0.05):
        for dx in (0.3, 0.15, 0.45, 0.0, 0.6):
            arm = HumanArm(shoulder=(round(float(base[0]) + dx, 4), round(y, 4), round(top + 0.45, 4)))
            synthesizer = _Synthesizer(workspace, arm, rng, MIN_RATE, surroundings=surroundings, flanges=False)
            if not surroundings.poses_ok(synthesizer.pose(synthesizer.rest(), math.radians(25.0))[None], synthesizer.radii)[0]:
                continue
            targets = np.array([synthesizer.near_axis_target() for _ in range(120)])
            targets = targets[synthesizer.reachable(targets)]
            score = sum(
                bool(np.any(surroundings.poses_ok(arm_poses(arm, np.repeat(target[None], 2, axis=0), np.radians([25.0, 70.0]), synthesizer.facing), synthesizer.radii)))
                for target in targets
            )
            if score > best_score:
                best, best_score = arm, score
    if best is None:
        return HumanArm(shoulder=(round(float(base[0]) + 0.3, 4), round(y_edges[0] - 0.05, 4), round(top + 0.45, 4)))
    return best


@dataclass(frozen=True)
class _Surroundings:
    """What a pose may not touch: the table-top plane and the (inflated) boxes."""

    floor: float
    centers: np.ndarray  # (K, 3)
    rotations: np.ndarray  # (K, 3, 3)
    halves: np.ndarray  # (K, 3)

    @classmethod
    def of(cls, workspace: Workspace) -> _Surroundings:
        boxes = workspace.obstacles
        return cls(
            floor=table_top(workspace),
            centers=np.array([b.center for b in boxes]).reshape(-1, 3),
            rotations=np.array([b.rotation for b in boxes]).reshape(-1, 3, 3),
            # a cylinder or sphere is avoided as its bounding box: the poses only have to stay clear
            halves=np.array([b.half_extents for b in boxes]).reshape(-1, 3),
        )

    def poses_ok(self, poses: np.ndarray, radii: np.ndarray, margin: float = 0.005) -> np.ndarray:
        """Whether each pose (N, 4, 3) keeps every capsule (radii (3,)) off the floor and the boxes; (N,)."""
        s = np.linspace(0.0, 1.0, 7)[None, None, :, None]
        points = poses[:, :-1, None, :] + s * (poses[:, 1:, None, :] - poses[:, :-1, None, :])  # (N, 3, 7, 3)
        r = radii[None, :, None] + margin
        ok = np.all(points[..., 2] - r >= self.floor, axis=(1, 2))
        for center, rotation, half in zip(self.centers, self.rotations, self.halves):
            local = np.abs((points - center) @ rotation)
            inside = np.all(local < half + r[..., None], axis=-1)
            ok &= ~np.any(inside, axis=(1, 2))
        return ok


class _Synthesizer:
    def __init__(self, workspace: Workspace, arm: HumanArm, rng: np.random.Generator, rate: float,
                 surroundings: _Surroundings | None = None, flanges: bool = True) -> None:
        self.workspace, self.arm, self.rng, self.rate = workspace, arm, rng, rate
        self.surroundings = surroundings or _Surroundings.of(workspace)
        self.radii = np.asarray(arm.radii)
        self.shoulder = np.asarray(arm.shoulder)
        self.facing = facing_direction(arm, workspace.base)
        self.base = np.asarray(workspace.base)
        self.flanges = np.zeros((0, 3))
        if flanges:
            robot = get_robot(workspace.robot)
            points = robot.tool_positions(robot.sample(rng, 3000), self.base)
            self.flanges = points[self.reachable(points) & (points[:, 2] > self.surroundings.floor + 0.1)]
        self.tops = [(box, float(box.corners()[:, 2].max())) for box in workspace.obstacles if box.name != "table"]

    def reachable(self, points: np.ndarray) -> np.ndarray:
        distance = np.linalg.norm(points - self.shoulder, axis=-1)
        return (distance > 0.3) & (distance < 0.95 * self.arm.reach)

    def pose(self, hand: np.ndarray, swivel: float) -> np.ndarray:
        return arm_poses(self.arm, hand[None], swivel, self.facing)[0]

    # targets
    def rest(self) -> np.ndarray:
        """Hand in front of the body, low over the table: where it waits."""
        hand = self.shoulder + 0.33 * self.facing
        hand[2] = max(self.surroundings.floor + self.radii[2] + 0.12, self.shoulder[2] - 0.32)
        return hand

    def table_target(self) -> np.ndarray:
        """A point just above the table top or an object's top, within reach."""
        angle = math.atan2(self.facing[1], self.facing[0]) + self.rng.uniform(-1.1, 1.1)
        distance = self.rng.uniform(0.3, 0.9 * self.arm.reach)
        x, y = self.shoulder[:2] + distance * np.array([math.cos(angle), math.sin(angle)])
        z = self.surroundings.floor
        for box, top in self.tops:
            if box.contains(np.array([[x, y, box.center[2]]]))[0]:
                z = max(z, top)
        return np.array([x, y, z + self.radii[2] + self.rng.uniform(0.03, 0.12)])

    def robot_target(self) -> np.ndarray:
        """A point the robot's arm passes: a flange position, or near its shoulder-pan axis."""
        if len(self.flanges) and self.rng.random() < 0.5:
            return self.flanges[self.rng.integers(len(self.flanges))] + self.rng.normal(0.0, 0.02, 3)
        return self.near_axis_target()

    def near_axis_target(self) -> np.ndarray:
        """A point 0.2-0.45 m from the robot's shoulder-pan axis, on the worker's side, 0.15-0.55 m up."""
        toward = math.atan2(self.shoulder[1] - self.base[1], self.shoulder[0] - self.base[0]) + self.rng.uniform(-0.7, 0.7)
        radius = self.rng.uniform(0.2, 0.45)
        return self.base + np.array(
            [radius * math.cos(toward), radius * math.sin(toward), self.surroundings.floor - self.base[2] + self.rng.uniform(0.15, 0.55)]
        )

    def reach(self, hand0: np.ndarray, swivel0: float, hand1: np.ndarray, swivel1: float) -> np.ndarray | None:
        """Poses (N, 4, 3) of a minimum-jerk reach, samples after the start to the end; None if it hits something."""
        distance = float(np.linalg.norm(hand1 - hand0))
        seconds = float(np.clip((0.45 + 0.9 * distance) * self.rng.uniform(0.85, 1.2), 0.4, 2.5))
        height = self.rng.uniform(0.0, 0.12) * min(1.0, distance / 0.4)  # hands arc up a little
        for _ in range(8):
            count = max(2, round(seconds * self.rate))
            s = minimum_jerk(np.arange(1, count + 1) / count)
            hands = hand0 + s[:, None] * (hand1 - hand0)
            hands[:, 2] += height * 4.0 * s * (1.0 - s)
            poses = arm_poses(self.arm, hands, swivel0 + s * (swivel1 - swivel0), self.facing)
            # the elbow swings fast where the shoulder-wrist line turns past the vertical: a slower reach
            over = self.overspeed(np.concatenate([self.pose(hand0, swivel0)[None], poses]))
            if over <= 1.0:
                break
            seconds *= over * 1.02
        else:
            return None
        return poses if np.all(self.surroundings.poses_ok(poses, self.radii)) else None

    def overspeed(self, poses: np.ndarray) -> float:
        """Largest ratio of a joint's speed between samples of ``poses`` (N, 4, 3) to its bound (the elbow and
        wrist :data:`BODY_SPEED_M_S`, the hand tip :data:`HAND_SPEED_M_S`, times :data:`SPEED_MARGIN`)."""
        speeds = np.linalg.norm(np.diff(poses[:, 1:], axis=0), axis=-1) * self.rate
        bounds = SPEED_MARGIN * np.array([BODY_SPEED_M_S, BODY_SPEED_M_S, HAND_SPEED_M_S])
        return float(np.max(speeds / bounds)) if len(speeds) else 0.0

    def run(self, samples: int) -> np.ndarray:
        swivel = math.radians(25.0)
        hand = self.rest()
        start = self.pose(hand, swivel)
        if not self.surroundings.poses_ok(start[None], self.radii)[0]:
            for _ in range(200):
                hand = self.table_target()
                start = self.pose(hand, swivel)
                if self.surroundings.poses_ok(start[None], self.radii)[0]:
                    break
            else:
                raise MotionError(
                    f"the arm at shoulder {list(self.arm.shoulder)} finds no pose clear of the table and the obstacles; "
                    "move the shoulder (human.shoulder) into free space above the table"
                )
        hand = start[3].copy()  # where the pose put the tip
        rest_hand = hand.copy()
        poses = [start]
        used = 1
        while used < samples:
            hold = self.rng.uniform(0.3, 1.5)
            poses.extend([poses[-1]] * max(1, round(hold * self.rate)))
            used = len(poses)
            if used >= samples:
                break
            roll = self.rng.random()
            for _ in range(30):
                if roll < 0.4:
                    target = self.robot_target()
                elif roll < 0.8:
                    target = self.table_target()
                else:
                    target = rest_hand
                if (roll < 0.8 and not self.reachable(target[None])[0]) or np.linalg.norm(target - hand) < 0.1:
                    roll = self.rng.random()
                    continue
                swivel1 = math.radians(self.rng.uniform(10.0, 40.0))
                moved = self.reach(hand, swivel, target, swivel1)
                if moved is None:  # over a tall object a worker lifts the elbow out to the side
                    swivel1 = math.radians(self.rng.uniform(55.0, 80.0))
                    moved = self.reach(hand, swivel, target, swivel1)
                if moved is not None and used + len(moved) < samples:  # a still sample ends every reach
                    poses.extend(moved)
                    hand, swivel = moved[-1][3].copy(), swivel1
                    break
                roll = self.rng.random()
            used = len(poses)
        return np.asarray(poses[:samples])


def synthesize_motion(workspace: Workspace, arm: HumanArm, seed: int, duration: float = 60.0, rate: float = 30.0) -> HumanMotion:
    """A plausible worker's arm motion in ``workspace``, a pure function of ``seed``.

    The hand makes minimum-jerk reaches between targets: over the table top
    and the objects' tops, into the robot's space (flange positions of random
    robot configurations, points near its shoulder-pan axis) and back to a
    rest in front of the body, each followed by a pause (0.3-1.5 s). Reaches
    that would bring a capsule onto the table top or into an obstacle are
    not made. The motion starts at rest and ends still (no reach is cut off).

    Args:
        workspace: the cell; its boxes and table top bound the arm.
        arm: the worker's arm.
        seed: seed of every random choice.
        duration: length of the motion [s], > 0.
        rate: samples per second [Hz], >= 30.

    Returns:
        samples at ``k / rate`` for ``k = 0 .. round(duration * rate)``.
    """
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and 0 < duration <= 24 * 3600):
        raise MotionError(f"duration must be a number of seconds in (0, 86400], got {duration!r}")
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and MIN_RATE <= rate <= 1000):
        raise MotionError(f"rate must be in [{MIN_RATE:g}, 1000] Hz, got {rate!r}")
    samples = max(2, round(duration * rate) + 1)
    synthesizer = _Synthesizer(workspace, arm, np.random.default_rng(seed), float(rate))
    joints = synthesizer.run(samples)
    return HumanMotion(times=np.arange(samples) / float(rate), joints=joints)
