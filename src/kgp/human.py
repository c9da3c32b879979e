"""The human worker's arm: its capsules, its motion over time, and a synthesiser.

The arm is four points, the *joints* shoulder, elbow, wrist and hand, where
"hand" is the hand's tip; three capsules join them: upper arm (shoulder ->
elbow), forearm (elbow -> wrist) and hand (wrist -> hand tip). A motion is
the four joints sampled at strictly increasing times, as a motion-capture
system records them (CSV, see docs/formats.md, "Human motion (CSV)").

Since no recordings come with kgp, :func:`synthesize_motion` makes plausible
worker motions: minimum-jerk reaches of the hand (Flash & Hogan, 1985) between
targets over the table and into the robot's space, pauses between them, the
elbow from two-link inverse kinematics with a swivel angle that keeps it
below the shoulder-hand line and a little outward.

For planning, :meth:`HumanMotion.at` gives the joints at any time (linear
interpolation), and :func:`add_arm` / :func:`set_arm_pose` put the capsules
into a pybullet client, e.g. the collision checker's.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kgp._io import atomic_path
from kgp.arm import JOINTS, LENGTH_RANGE, RADIUS_RANGE, SEGMENTS, SIDES, HumanArm  # noqa: F401 - the arm value, re-exported
from kgp.errors import MotionError
from kgp.formats import MOTION_COLUMNS
from kgp.robot import get_robot

if TYPE_CHECKING:
    from kgp.workspace import Workspace

#: Lowest sample rate the synthesiser writes [Hz]: a 1 m/s reach moves <= 3.3 cm per sample.
MIN_RATE = 30.0


def segment_lengths(joints: np.ndarray) -> np.ndarray:
    """Lengths [m] of the three segments of joints (..., 4, 3); shape (..., 3)."""
    joints = np.asarray(joints, dtype=float)
    return np.linalg.norm(np.diff(joints, axis=-2), axis=-1)


# --- the motion ---------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class HumanMotion:
    """The arm's joints over time.

    Attributes:
        times: sample times [s], (T,), finite and strictly increasing.
        joints: shoulder, elbow, wrist, hand tip at each time [m], (T, 4, 3).

    Both arrays are read-only copies. Between samples the joints are
    interpolated linearly, so segment lengths hold exactly only at samples.
    """

    times: np.ndarray
    joints: np.ndarray

    def __post_init__(self) -> None:
        times = np.array(self.times, dtype=float)
        joints = np.array(self.joints, dtype=float)
        if times.ndim != 1 or len(times) == 0:
            raise MotionError(f"times must be a non-empty (T,) array [s], got shape {times.shape}")
        if joints.shape != (len(times), 4, 3):
            raise MotionError(f"joints must have shape (T, 4, 3) = ({len(times)}, 4, 3), got {joints.shape}")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(joints))):
            raise MotionError("times and joints must be finite numbers (no NaN or infinity)")
        steps = np.diff(times)
        if np.any(steps <= 0):
            i = int(np.flatnonzero(steps <= 0)[0]) + 1
            raise MotionError(f"times must strictly increase; sample {i} at t={times[i]!r} s follows t={times[i - 1]!r} s")
        times.setflags(write=False)
        joints.setflags(write=False)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "joints", joints)

    def __len__(self) -> int:
        return len(self.times)

    @property
    def start(self) -> float:
        return float(self.times[0])

    @property
    def end(self) -> float:
        return float(self.times[-1])

    @property
    def duration(self) -> float:
        """Time from the first sample to the last [s]."""
        return self.end - self.start

    def at(self, t) -> np.ndarray:
        """Joints at time(s) ``t`` [s]: (4, 3) for a number, (N, 4, 3) for N times.

        Linear interpolation between samples; before the first sample the
        first pose holds, after the last the last one.
        """
        t_arr = np.asarray(t, dtype=float)
        flat = np.atleast_1d(t_arr).ravel()
        if len(self.times) == 1:
            out = np.broadcast_to(self.joints[0], (len(flat), 4, 3)).copy()
        else:
            clamped = np.clip(flat, self.times[0], self.times[-1])
            i = np.clip(np.searchsorted(self.times, clamped, side="right") - 1, 0, len(self.times) - 2)
            w = ((clamped - self.times[i]) / (self.times[i + 1] - self.times[i]))[:, None, None]
            out = (1.0 - w) * self.joints[i] + w * self.joints[i + 1]
        return out[0] if t_arr.ndim == 0 else out.reshape(t_arr.shape + (4, 3))

    def window(self, t: float, horizon: float, step: float = 1 / 30) -> np.ndarray:
        """Joints at ``t, t + step, ...`` up to ``t + horizon`` (included) [s]; (K, 4, 3).

        A short look-ahead for collision checks: the arm wherever it will be soon.
        """
        if not (horizon >= 0 and step > 0):
            raise MotionError(f"a look-ahead needs horizon >= 0 and step > 0 [s], got {horizon}, {step}")
        count = int(math.floor(horizon / step + 1e-9)) + 1
        times = t + step * np.arange(count)
        if times[-1] < t + horizon - 1e-12:
            times = np.append(times, t + horizon)
        return self.at(times)


def read_motion_csv(path: str | os.PathLike) -> HumanMotion:
    """Read a motion CSV (header :data:`kgp.formats.MOTION_COLUMNS`); errors name the file and line."""
    path = Path(path)
    try:
        handle = path.open(newline="")
    except FileNotFoundError:
        raise MotionError(f"{path}: no such motion file") from None
    except (IsADirectoryError, PermissionError) as exc:
        raise MotionError(f"{path}: cannot read: {exc.__class__.__name__}") from None
    rows: list[list[float]] = []
    with handle:
        try:
            reader = csv.reader(handle)
            header = next(reader, None)
            if header is None:
                raise MotionError(f"{path}: empty file; expected the header {','.join(MOTION_COLUMNS)}")
            names = [name.strip() for name in header]
            if names != list(MOTION_COLUMNS):
                raise MotionError(f"{path}: line 1: header must be exactly {','.join(MOTION_COLUMNS)}, got {','.join(header)}")
            for row in reader:
                line = reader.line_num
                if not row or all(not cell.strip() for cell in row):
                    continue
                if len(row) != len(MOTION_COLUMNS):
                    raise MotionError(f"{path}: line {line}: {len(row)} values, expected {len(MOTION_COLUMNS)} ({','.join(MOTION_COLUMNS)})")
                values = []
                for name, cell in zip(MOTION_COLUMNS, row):
                    try:
                        value = float(cell)
                    except ValueError:
                        raise MotionError(f"{path}: line {line}: {name} is not a number: {cell.strip()!r}") from None
                    if not math.isfinite(value):
                        raise MotionError(f"{path}: line {line}: {name} is {cell.strip()}; values must be finite numbers")
                    values.append(value)
                if rows and values[0] <= rows[-1][0]:
                    raise MotionError(
                        f"{path}: line {line}: t={row[0].strip()} does not come after t={rows[-1][0]!r}; times must strictly increase"
                    )
                rows.append(values)
        except UnicodeDecodeError:
            raise MotionError(f"{path}: not a text (CSV) file") from None
        except csv.Error as exc:
            raise MotionError(f"{path}: not valid CSV: {exc}") from None
    if not rows:
        raise MotionError(f"{path}: no samples after the header")
    data = np.asarray(rows)
    return HumanMotion(times=data[:, 0], joints=data[:, 1:].reshape(-1, 4, 3))


def write_motion_csv(motion: HumanMotion, path: str | os.PathLike) -> None:
    """Write ``motion`` as CSV, atomically; numbers are written exactly (shortest round trip)."""
    flat = np.concatenate([motion.times[:, None], motion.joints.reshape(len(motion), 12)], axis=1)
    with atomic_path(path) as tmp:
        with tmp.open("w", newline="") as handle:
            handle.write(",".join(MOTION_COLUMNS) + "\n")
            for row in flat.tolist():
                handle.write(",".join(map(repr, row)) + "\n")


# --- poses from a hand position -------------------------------------------------------------
def minimum_jerk(s) -> np.ndarray:
    """The minimum-jerk profile ``10 s^3 - 15 s^4 + 6 s^5`` of normalised time ``s`` in [0, 1].

    Position fraction of a point-to-point reach (Flash & Hogan, 1985):
    velocity and acceleration are zero at both ends.
    """
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    return s**3 * (10.0 + s * (-15.0 + 6.0 * s))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _facing(arm: HumanArm, target_xy) -> np.ndarray:
    """Horizontal unit vector from the shoulder towards ``target_xy`` (the robot: the worker works with it)."""
    d = np.array([target_xy[0] - arm.shoulder[0], target_xy[1] - arm.shoulder[1], 0.0])
    n = np.linalg.norm(d)
    return d / n if n > 1e-9 else np.array([1.0, 0.0, 0.0])


def arm_poses(arm: HumanArm, hands: np.ndarray, swivel, facing: np.ndarray) -> np.ndarray:
    """Joints (N, 4, 3) [m] that put the hand tip at (or, out of reach, towards) ``hands`` (N, 3).

    The hand segment points from the shoulder towards the tip, tilted down;
    the wrist lies behind the tip on that line; the elbow comes from two-link
    inverse kinematics (shoulder -> wrist), rotated about the shoulder-wrist
    line by ``swivel`` [rad] (N,) from straight down towards the arm's
    outer side (the worker's right for a right arm, given ``facing``).
    A wrist out of reach is pulled in and the tip moves with it, so the
    segment lengths always hold exactly.
    """
    l1, l2, l3 = arm.upper_arm, arm.forearm, arm.hand
    shoulder = np.asarray(arm.shoulder)
    hands = np.atleast_2d(np.asarray(hands, dtype=float))
    swivel = np.broadcast_to(np.asarray(swivel, dtype=float), (len(hands),))
    down = np.array([0.0, 0.0, -1.0])
    outward = np.cross(facing, -down) * (1.0 if arm.side == "right" else -1.0)

    to_hand = hands - shoulder
    direction = np.where(np.linalg.norm(to_hand, axis=-1, keepdims=True) > 1e-9, to_hand, facing)
    hand_dir = _unit(_unit(direction) + 0.35 * down)
    wrists = hands - l3 * hand_dir
    reach = wrists - shoulder
    distance = np.linalg.norm(reach, axis=-1, keepdims=True)
    lo, hi = abs(l1 - l2) + 0.02, 0.985 * (l1 + l2)
    distance_ok = np.clip(distance, lo, hi)
    axis = np.where(distance > 1e-9, reach / np.maximum(distance, 1e-12), facing)
    wrists = shoulder + axis * distance_ok
    hands = wrists + l3 * hand_dir

    d = distance_ok[:, 0]
    along = (l1**2 - l2**2 + d**2) / (2 * d)
    radius = np.sqrt(np.maximum(l1**2 - along**2, 0.0))
    e_down = down - (axis @ down)[:, None] * axis
    e_down_norm = np.linalg.norm(e_down, axis=-1, keepdims=True)
    fallback = facing - (axis @ facing)[:, None] * axis  # arm straight up or down: bend forward
    e_down = np.where(e_down_norm > 1e-6, e_down, fallback)
    e_down = _unit(e_down)
    e_out = np.cross(axis, e_down)
    e_out *= np.sign(np.sum(e_out * outward, axis=-1, keepdims=True) + 1e-12)
    elbows = shoulder + along[:, None] * axis + radius[:, None] * (
        np.cos(swivel)[:, None] * e_down + np.sin(swivel)[:, None] * e_out
    )
    return np.stack([np.broadcast_to(shoulder, hands.shape), elbows, wrists, hands], axis=1)


# --- synthesis ----------------------------------------------------------------------------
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
    scene = _Scene.of(workspace)
    rng = np.random.default_rng(0)
    best, best_score = None, -1
    for y in (y_edges[0] - 0.05, y_edges[1] + 0.05):
        for dx in (0.3, 0.15, 0.45, 0.0, 0.6):
            arm = HumanArm(shoulder=(round(float(base[0]) + dx, 4), round(y, 4), round(top + 0.45, 4)))
            synthesizer = _Synthesizer(workspace, arm, rng, MIN_RATE, scene=scene, flanges=False)
            if not scene.poses_ok(synthesizer.pose(synthesizer.rest(), math.radians(25.0))[None], synthesizer.radii)[0]:
                continue
            targets = np.array([synthesizer.near_axis_target() for _ in range(120)])
            targets = targets[synthesizer._reachable(targets)]
            score = sum(
                bool(np.any(scene.poses_ok(arm_poses(arm, np.repeat(target[None], 2, axis=0), np.radians([25.0, 70.0]), synthesizer.facing), synthesizer.radii)))
                for target in targets
            )
            if score > best_score:
                best, best_score = arm, score
    if best is None:
        return HumanArm(shoulder=(round(float(base[0]) + 0.3, 4), round(y_edges[0] - 0.05, 4), round(top + 0.45, 4)))
    return best


@dataclass(frozen=True)
class _Scene:
    """What a pose may not touch: the table-top plane and the (inflated) boxes."""

    floor: float
    centers: np.ndarray  # (K, 3)
    rotations: np.ndarray  # (K, 3, 3)
    halves: np.ndarray  # (K, 3)

    @classmethod
    def of(cls, workspace: Workspace) -> "_Scene":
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
                 scene: _Scene | None = None, flanges: bool = True) -> None:
        self.workspace, self.arm, self.rng, self.rate = workspace, arm, rng, rate
        self.scene = scene or _Scene.of(workspace)
        self.radii = np.asarray(arm.radii)
        self.shoulder = np.asarray(arm.shoulder)
        self.facing = _facing(arm, workspace.base)
        self.base = np.asarray(workspace.base)
        self.flanges = np.zeros((0, 3))
        if flanges:
            robot = get_robot(workspace.robot)
            points = robot.tool_positions(robot.sample(rng, 3000), self.base)
            self.flanges = points[self._reachable(points) & (points[:, 2] > self.scene.floor + 0.1)]
        self.tops = [(box, float(box.corners()[:, 2].max())) for box in workspace.obstacles if box.name != "table"]

    def _reachable(self, points: np.ndarray) -> np.ndarray:
        distance = np.linalg.norm(points - self.shoulder, axis=-1)
        return (distance > 0.3) & (distance < 0.95 * self.arm.reach)

    def pose(self, hand: np.ndarray, swivel: float) -> np.ndarray:
        return arm_poses(self.arm, hand[None], swivel, self.facing)[0]

    # targets
    def rest(self) -> np.ndarray:
        """Hand in front of the body, low over the table: where it waits."""
        hand = self.shoulder + 0.33 * self.facing
        hand[2] = max(self.scene.floor + self.radii[2] + 0.12, self.shoulder[2] - 0.32)
        return hand

    def table_target(self) -> np.ndarray:
        """A point just above the table top or an object's top, within reach."""
        angle = math.atan2(self.facing[1], self.facing[0]) + self.rng.uniform(-1.1, 1.1)
        distance = self.rng.uniform(0.3, 0.9 * self.arm.reach)
        x, y = self.shoulder[:2] + distance * np.array([math.cos(angle), math.sin(angle)])
        z = self.scene.floor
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
            [radius * math.cos(toward), radius * math.sin(toward), self.scene.floor - self.base[2] + self.rng.uniform(0.15, 0.55)]
        )

    def reach(self, hand0: np.ndarray, swivel0: float, hand1: np.ndarray, swivel1: float) -> np.ndarray | None:
        """Poses (N, 4, 3) of a minimum-jerk reach, samples after the start to the end; None if it hits something."""
        distance = float(np.linalg.norm(hand1 - hand0))
        seconds = float(np.clip((0.45 + 0.9 * distance) * self.rng.uniform(0.85, 1.2), 0.4, 2.5))
        count = max(2, round(seconds * self.rate))
        s = minimum_jerk(np.arange(1, count + 1) / count)
        lift = self.rng.uniform(0.0, 0.12) * min(1.0, distance / 0.4) * 4.0 * s * (1.0 - s)  # hands arc up a little
        hands = hand0 + s[:, None] * (hand1 - hand0)
        hands[:, 2] += lift
        poses = arm_poses(self.arm, hands, swivel0 + s * (swivel1 - swivel0), self.facing)
        return poses if np.all(self.scene.poses_ok(poses, self.radii)) else None

    def run(self, samples: int) -> np.ndarray:
        swivel = math.radians(25.0)
        hand = self.rest()
        start = self.pose(hand, swivel)
        if not self.scene.poses_ok(start[None], self.radii)[0]:
            for _ in range(200):
                hand = self.table_target()
                start = self.pose(hand, swivel)
                if self.scene.poses_ok(start[None], self.radii)[0]:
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
                if (roll < 0.8 and not self._reachable(target[None])[0]) or np.linalg.norm(target - hand) < 0.1:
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


# --- pybullet bodies --------------------------------------------------------------------------
def _segment_frames(joints) -> tuple[list, list]:
    """Centres (3, 3) and quaternions (3, 4) (x, y, z, w) that turn a capsule along +z onto each segment.

    Plain floats, not numpy: for three segments this is ~10x faster, and it
    runs once per collision check against a moving arm.
    """
    points = joints.tolist() if isinstance(joints, np.ndarray) else [list(map(float, j)) for j in joints]
    centers, quats = [], []
    for (ax, ay, az), (bx, by, bz) in zip(points[:-1], points[1:]):
        dx, dy, dz = bx - ax, by - ay, bz - az
        n = math.sqrt(dx * dx + dy * dy + dz * dz) or 1.0
        dx, dy, dz = dx / n, dy / n, dz / n
        # Half-way between +z and d: axis z x d = (-dy, dx, 0), w = 1 + z.d, normalised.
        qx, qy, qw = -dy, dx, 1.0 + dz
        m = math.sqrt(qx * qx + qy * qy + qw * qw)
        quats.append([qx / m, qy / m, 0.0, qw / m] if m > 1e-9 else [1.0, 0.0, 0.0, 0.0])
        centers.append([(ax + bx) / 2, (ay + by) / 2, (az + bz) / 2])
    return centers, quats


def add_arm(client: int, arm: HumanArm, joints=None, rgba=None, collision: bool = True) -> tuple[int, int, int]:
    """Create the arm's three capsule bodies (upper arm, forearm, hand) in pybullet ``client``.

    Static bodies (mass 0) of the arm's lengths and radii; with ``rgba`` they
    also get a visual, with ``collision=False`` only that. They start at
    ``joints`` (4, 3) [m], by default the arm hanging straight down.
    Returns the body ids, in segment order.
    """
    from kgp._quiet import import_pybullet

    p = import_pybullet()
    bodies = []
    for length, radius in zip(arm.lengths, arm.radii):
        shape = p.createCollisionShape(p.GEOM_CAPSULE, radius=float(radius), height=float(length), physicsClientId=client) if collision else -1
        visual = -1
        if rgba is not None:
            visual = p.createVisualShape(p.GEOM_CAPSULE, radius=float(radius), length=float(length), rgbaColor=list(rgba), physicsClientId=client)
        bodies.append(p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape, baseVisualShapeIndex=visual, physicsClientId=client))
    ids = (bodies[0], bodies[1], bodies[2])
    if joints is None:
        joints = np.asarray(arm.shoulder) - np.outer([0.0, *np.cumsum(arm.lengths)], [0.0, 0.0, 1.0])
    set_arm_pose(client, ids, joints)
    return ids


def set_arm_pose(client: int, bodies: tuple[int, int, int], joints) -> None:
    """Move the capsule bodies from :func:`add_arm` onto joints (4, 3) [m].

    Each capsule keeps its own length; with joints whose segment lengths
    differ (interpolated samples), each is centred on its segment.
    """
    from kgp._quiet import import_pybullet

    p = import_pybullet()
    if np.shape(joints) != (4, 3):
        raise MotionError(f"arm joints must have shape (4, 3), got {np.shape(joints)}")
    centers, quats = _segment_frames(joints)
    for body, center, quat in zip(bodies, centers, quats):
        p.resetBasePositionAndOrientation(body, center, quat, physicsClientId=client)


def load_scene_with_arm(workspace: str | os.PathLike, motion: str | os.PathLike | None = None):
    """A workspace file with its worker's arm, and the arm's motion.

    The arm is the file's ``human:`` section, or :func:`default_arm` where it has
    none; the motion is ``motion`` or the section's ``motion:`` file.

    Returns:
        (workspace with ``human`` set, :class:`HumanMotion`, the motion file's path).
    """
    from dataclasses import replace

    from kgp.errors import InputError
    from kgp.workspace import load_workspace

    scene = load_workspace(workspace)
    if motion is None:
        if scene.human is None or scene.human.motion is None:
            raise InputError(f"give --human MOTION.csv: {workspace} has no human.motion")
        motion = scene.human.motion
    if scene.human is None:
        scene = replace(scene, human=default_arm(scene))
    return scene, read_motion_csv(motion), Path(motion)
