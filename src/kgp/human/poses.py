"""Poses of the worker's arm that put its hand at a point: two-link inverse kinematics with a
swivel angle, and the minimum-jerk profile of a reach (Flash & Hogan, 1985)."""

from __future__ import annotations

import numpy as np

from kgp.world.arm import HumanArm


def minimum_jerk(s) -> np.ndarray:
    """The minimum-jerk profile ``10 s^3 - 15 s^4 + 6 s^5`` of normalised time ``s`` in [0, 1].

    Position fraction of a point-to-point reach (Flash & Hogan, 1985):
    velocity and acceleration are zero at both ends.
    """
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    return s**3 * (10.0 + s * (-15.0 + 6.0 * s))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def facing_direction(arm: HumanArm, target_xy) -> np.ndarray:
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
