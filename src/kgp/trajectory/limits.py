"""Joint velocity, acceleration and (optionally) jerk limits of a timed motion: the robot's own
(:attr:`kgp.robot.Robot.max_velocity`, :attr:`~kgp.robot.Robot.max_acceleration`), scaled."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kgp.errors import TrajectoryError
from kgp.robot import UR5E, Robot


def _scale(value: float, what: str) -> float:
    value = float(value)
    if not (math.isfinite(value) and 0.0 < value <= 1.0):
        raise TrajectoryError(f"{what} must be in (0, 1], got {value:g}")
    return value


def check_scales(velocity_scale: float, acceleration_scale: float, jerk: float | None) -> tuple[float, float, float | None]:
    """The scales as floats in (0, 1] and the jerk [rad/s^3] as a positive float or None; TrajectoryError
    (one line naming the option) otherwise. Callers refuse bad options with it before reading any file."""
    v = _scale(velocity_scale, "--velocity-scale")
    a = _scale(acceleration_scale, "--acceleration-scale")
    if jerk is not None:
        jerk = float(jerk)
        if not (math.isfinite(jerk) and jerk > 0.0):
            raise TrajectoryError(f"--jerk must be a positive number [rad/s^3], got {jerk:g}")
    return v, a, jerk


@dataclass(frozen=True)
class Limits:
    """Per-joint limits a trajectory keeps at every instant.

    Attributes:
        velocity: |dq| bound per joint [rad/s], (6,), scale applied.
        acceleration: |ddq| bound per joint [rad/s^2], (6,), scale applied.
        jerk: |dddq| bound per joint [rad/s^3], (6,), or None for no jerk limit
            (acceleration may step, as in a UR controller's own trapezoidal movej).
        velocity_scale, acceleration_scale: the factors in (0, 1] applied to the
            robot's limits, as MoveIt's scaling factors.
    """

    velocity: tuple[float, ...]
    acceleration: tuple[float, ...]
    jerk: tuple[float, ...] | None = None
    velocity_scale: float = 1.0
    acceleration_scale: float = 1.0

    @classmethod
    def of(cls, robot: Robot, velocity_scale: float = 1.0, acceleration_scale: float = 1.0,
           jerk: float | None = None) -> Limits:
        """``robot``'s limits scaled by ``velocity_scale`` and ``acceleration_scale``.

        ``jerk`` [rad/s^3] is not scaled (robot makers publish none; it is the
        caller's choice); None means no jerk limit.

        Raises:
            TrajectoryError: a scale or the jerk is out of range (:func:`check_scales`), or the
                robot's URDF gives a joint no speed limit (``<limit velocity>``).
        """
        v, a, jerk = check_scales(velocity_scale, acceleration_scale, jerk)
        unknown = [name for name, speed in zip(robot.joint_names, robot.max_velocity) if not speed > 0]
        if unknown:
            raise TrajectoryError(f"robot {robot.name[-80:]!r} gives joint {unknown[0]} no speed limit (a URDF's <limit "
                                  "velocity>); a timed trajectory keeps the robot's own limits, so add them to its URDF")
        return cls(
            velocity=tuple(speed * v for speed in robot.max_velocity),
            acceleration=tuple(limit * a for limit in robot.max_acceleration),
            jerk=None if jerk is None else (jerk,) * robot.dof,
            velocity_scale=v,
            acceleration_scale=a,
        )

    @classmethod
    def ur5e(cls, velocity_scale: float = 1.0, acceleration_scale: float = 1.0,
             jerk: float | None = None) -> Limits:
        """:meth:`of` the UR5e (its datasheet's pi rad/s, 5 rad/s^2), named so: a caller that times a
        known UR5e motion (tests, tools) says so; the library times the path's robot."""
        return cls.of(UR5E, velocity_scale, acceleration_scale, jerk)

    @property
    def velocity_array(self) -> np.ndarray:
        return np.asarray(self.velocity, dtype=float)

    @property
    def acceleration_array(self) -> np.ndarray:
        return np.asarray(self.acceleration, dtype=float)

    def to_dict(self) -> dict:
        return {
            "velocity": list(self.velocity),
            "acceleration": list(self.acceleration),
            "jerk": None if self.jerk is None else list(self.jerk),
            "velocity_scale": self.velocity_scale,
            "acceleration_scale": self.acceleration_scale,
        }


def rest_to_rest_time(distance: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
    """Shortest time to move ``distance`` [rad] from rest to rest under |v| <= velocity,
    |a| <= acceleration, no jerk limit: bang-coast-bang when the joint reaches its top
    speed (``distance >= v^2 / a``), bang-bang otherwise. Broadcasts; result [s]."""
    d = np.abs(np.asarray(distance, dtype=float))
    v = np.asarray(velocity, dtype=float)
    a = np.asarray(acceleration, dtype=float)
    return np.where(d >= v * v / a, d / v + v / a, 2.0 * np.sqrt(d / a))


def optimal_duration(waypoints: np.ndarray, limits: Limits) -> float:
    """The time-optimal duration [s] of a motion that stops at each waypoint.

    Each segment takes the rest-to-rest time of its slowest joint (the others can
    always be slowed to finish with it); no jerk limit. This is the lower bound a
    stop-at-each-waypoint trajectory is measured against.

    Args:
        waypoints: (W, 6) [rad].
    """
    q = np.asarray(waypoints, dtype=float).reshape(-1, 6)
    if len(q) < 2:
        return 0.0
    per_joint = rest_to_rest_time(np.diff(q, axis=0), limits.velocity_array, limits.acceleration_array)
    return float(per_joint.max(axis=1).sum())


def arrival_times(waypoints: np.ndarray, distances: np.ndarray, limits: Limits) -> np.ndarray:
    """When [s] a motion that starts at rest on ``waypoints[0]`` and stops at each waypoint,
    time-optimally within ``limits`` (no jerk limit), gets to each of ``distances`` [rad] of
    max-norm arc length along the polyline; (M,).

    Each segment's path parameter ``s`` in [0, 1] follows the rest-to-rest profile of its
    slowest joint (bang-coast-bang, or bang-bang when the top speed is not reached): the
    profile :func:`kgp.trajectory.time_parameterise` samples, up to rounding each segment's
    duration up to a sample period. A distance past the end gets the end's time.

    Args:
        waypoints: (W, 6) [rad].
        distances: (M,) [rad], max-norm arc length from ``waypoints[0]``.
    """
    q = np.asarray(waypoints, dtype=float).reshape(-1, 6)
    x = np.asarray(distances, dtype=float).reshape(-1)
    if len(q) < 2 or not len(x):
        return np.zeros(len(x))
    step = np.abs(np.diff(q, axis=0))
    lengths = step.max(axis=1)
    moving = lengths > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        # the path parameter's speed and acceleration bounds: the tightest joint of each segment
        top = np.where(moving, np.min(np.where(step > 0, limits.velocity_array / step, np.inf), axis=1), 1.0)
        push = np.where(moving, np.min(np.where(step > 0, limits.acceleration_array / step, np.inf), axis=1), 1.0)
    ramp = top * top / (2.0 * push)  # s covered while speeding up to the top
    triangle = 2.0 * ramp >= 1.0
    duration = np.where(moving, np.where(triangle, 2.0 * np.sqrt(1.0 / push), 1.0 / top + top / push), 0.0)
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    begins = np.concatenate([[0.0], np.cumsum(duration)])
    i = np.clip(np.searchsorted(cumulative, x, side="right") - 1, 0, len(lengths) - 1)
    s = np.clip((x - cumulative[i]) / np.where(moving[i], lengths[i], 1.0), 0.0, 1.0)
    a, v, r, total = push[i], top[i], ramp[i], duration[i]
    rising = np.sqrt(2.0 * s / a)
    falling = total - np.sqrt(2.0 * np.clip(1.0 - s, 0.0, None) / a)
    coasting = v / a + (s - r) / v
    inside = np.where(triangle[i], np.where(s <= 0.5, rising, falling),
                      np.where(s <= r, rising, np.where(s <= 1.0 - r, coasting, falling)))
    return begins[i] + np.where(moving[i], inside, 0.0)
