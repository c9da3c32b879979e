"""Timed execution: the robot follows the timed trajectory of its path, not a constant speed.

The loop of :mod:`kgp.simulate.episode` (``SimulationConfig(timed=True)``), with the
robot's motion given by :func:`kgp.trajectory.time_parameterise`: it accelerates and
decelerates within the UR5e's limits (pi rad/s, 5 rad/s^2 per joint, times the config's
scales) and stops at every waypoint, every state on its checked path.

What changes against the constant-speed loop:

* The robot has a velocity, and it cannot stop at once. When a collision is coming it
  brakes at the acceleration limit along its current segment (still on the checked
  path); a re-plan starts where and when it will come to rest (the planner sees the arm
  where it will be then), so the new motion's first stretch is that braking, within
  the limits.
* The look-ahead covers at least the stopping time from the current velocity (plus one
  tick): the stretch it checks against the arm's future always includes the stop.
* Holding is braking to rest and staying there; moving on from a hold starts from rest.

The trajectory is sampled at a whole multiple of the control rate, at least
:data:`SAMPLE_RATE_HZ`; each tick advances that many samples, and every sample
executed is checked against the arm at its time.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from kgp.trajectory import Limits, time_parameterise

#: Lowest rate [Hz] at which a timed motion is sampled (and executed states checked):
#: at pi rad/s one sample is ~0.01 rad, the checker's resolution.
SAMPLE_RATE_HZ = 300.0


@dataclass(frozen=True, eq=False)
class Motion:
    """A timed motion: samples every ``1 / rate`` s, and the polyline they lie on.

    Attributes:
        positions: (N, 6) [rad].
        velocities: (N, 6) [rad/s].
        waypoints: (W, 6) the polyline [rad]; the robot is at rest on each.
        stops: sample index of each waypoint (W,).
    """

    positions: np.ndarray
    velocities: np.ndarray
    waypoints: np.ndarray
    stops: np.ndarray

    @classmethod
    def of_path(cls, path: np.ndarray, limits: Limits, rate: float) -> "Motion":
        trajectory = time_parameterise(path, limits, rate)
        return cls(trajectory.positions, trajectory.velocities, trajectory.waypoints, trajectory.waypoint_samples)

    @classmethod
    def rest(cls, q: np.ndarray) -> "Motion":
        q = np.asarray(q, dtype=float).reshape(1, 6)
        return cls(q, np.zeros((1, 6)), q, np.zeros(1, dtype=int))

    def __len__(self) -> int:
        return len(self.positions)

    def then(self, other: "Motion") -> "Motion":
        """This motion, then ``other`` (which starts at rest where this one ends)."""
        return Motion(
            np.vstack([self.positions, other.positions[1:]]),
            np.vstack([self.velocities, other.velocities[1:]]),
            np.vstack([self.waypoints, other.waypoints[1:]]),
            np.concatenate([self.stops, other.stops[1:] + len(self) - 1]),
        )

    def segment(self, k: int) -> int:
        """Index ``j`` of the waypoint that ends the segment sample ``k`` is on (``len`` at the end)."""
        return int(np.searchsorted(self.stops, k, side="right"))

    def path_from(self, k: int) -> np.ndarray:
        """The polyline still to go from sample ``k``: (1 + waypoints left, 6)."""
        return np.vstack([self.positions[k:k + 1], self.waypoints[self.segment(k):]])


def brake(motion: Motion, k: int, limits: Limits, rate: float) -> Motion:
    """From sample ``k``, decelerate at the acceleration limit along the current segment to rest.

    Jerk-free, like the trajectories: ``s(t) = s0 + v0 t - A t^2 / 2`` on the segment's
    path parameter, ``A`` the largest deceleration the joints allow on it. The stop lies
    on the segment because the planned motion itself could still stop by its end.
    """
    q, v = motion.positions[k], motion.velocities[k]
    j = motion.segment(k)
    if not np.any(v) or j >= len(motion.waypoints):
        return Motion.rest(q)
    a, b = motion.waypoints[j - 1], motion.waypoints[j]
    d = b - a
    moving = np.abs(d) > 0
    s0 = float((q - a) @ d / (d @ d))
    v0 = float(v @ d / (d @ d))
    deceleration = float(np.min(limits.acceleration_array[moving] / np.abs(d[moving])))
    stop = v0 / deceleration
    steps = max(1, math.ceil(stop * rate - 1e-9))
    t = np.minimum(np.arange(steps + 1) / rate, stop)
    s = np.minimum(s0 + v0 * t - 0.5 * deceleration * t * t, 1.0)
    positions = a + s[:, None] * d
    positions[0] = q
    velocities = (v0 - deceleration * t)[:, None] * d
    velocities[-1] = 0.0
    return Motion(positions, velocities, np.stack([q, positions[-1]]), np.array([0, steps]))


def back_along(trail: list[np.ndarray], q_stop: np.ndarray, length: float) -> np.ndarray:
    """The way back: from ``q_stop`` along the executed polyline ``trail`` (oldest first, its
    last point the robot's position when it began to brake, on the same segment as
    ``q_stop``) for ``length`` [rad] of max-norm arc length; (M, 6). Every point of it was
    on a checked path."""
    points = [q_stop]
    left = length
    for q in reversed(trail):
        step = float(np.max(np.abs(q - points[-1])))
        if step == 0.0:
            continue
        if step >= left:
            points.append(points[-1] + (q - points[-1]) * (left / step))
            break
        points.append(q)
        left -= step
    return np.asarray(points)


def stopping_time(motion: Motion, k: int, limits: Limits) -> float:
    """Time [s] to brake to rest from sample ``k`` (0 at rest)."""
    v = np.abs(motion.velocities[k])
    return float(np.max(v / limits.acceleration_array))


class TimedScene:
    """Look-ahead checks of a timed motion against the arm's motion (wraps a :class:`kgp.simulate.scene.ArmScene`)."""

    def __init__(self, scene, config) -> None:
        self.scene = scene
        self.config = config
        self.limits = Limits.ur5e(config.velocity_scale, config.acceleration_scale)
        self.per_tick = max(1, math.ceil(SAMPLE_RATE_HZ / config.rate_hz - 1e-9))
        self.rate = config.rate_hz * self.per_tick

    def window(self, motion: Motion, k: int) -> int:
        """Samples checked ahead of ``k``: the look-ahead, at least the stopping time plus one tick."""
        horizon = max(self.config.lookahead_s, stopping_time(motion, k, self.limits) + self.config.dt)
        return max(1, math.ceil(horizon * self.rate - 1e-9))

    def _checked(self, positions: np.ndarray) -> np.ndarray:
        """Indices of ``positions`` to check: one every checker resolution of travel, and the last."""
        keep, last = [], None
        resolution = self.scene.checker.resolution
        for i, q in enumerate(positions):
            if last is None or np.max(np.abs(q - last)) >= resolution or i == len(positions) - 1:
                keep.append(i)
                last = q
        return np.asarray(keep, dtype=int)

    def first_contact(self, motion: Motion, k: int, t: float, hold_at: int | None = None) -> float:
        """How long [s] after ``t`` the motion from sample ``k`` first meets the arm within the
        window; inf if it does not. With ``hold_at`` the robot stops at that sample (at rest)
        and stays there."""
        count = self.window(motion, k)
        index = k + np.arange(1, count + 1)
        index = np.minimum(index, len(motion) - 1 if hold_at is None else hold_at)
        positions = motion.positions[index]
        pick = self._checked(positions)
        if hold_at is not None:
            # holding at rest: the arm may still come at the robot within the window
            pick = np.unique(np.concatenate([pick, np.flatnonzero(index == index[-1])[::max(1, self.per_tick)]]))
        after = np.arange(1, count + 1)[pick] / self.rate  # the hold's samples keep their own times
        hit = self.scene.first_blocked(positions[pick], t + after)
        return math.inf if hit is None else float(after[hit])

    def ahead_blocked(self, motion: Motion, k: int, t: float, hold_at: int | None = None) -> bool:
        """Whether the motion from sample ``k`` at time ``t`` meets the arm within the window."""
        return self.first_contact(motion, k, t, hold_at) < math.inf

    def rest_blocked(self, motion: Motion, k: int, t: float) -> bool:
        """Whether the path beyond the window, checked against the arm now, is blocked."""
        beyond = min(k + self.window(motion, k), len(motion) - 1)
        rest = motion.path_from(beyond)
        if len(rest) < 2:
            return False
        checker = self.scene.at(t)  # the arm where it is now
        return any(not checker.is_motion_valid(a, b) for a, b in zip(rest[:-1], rest[1:]))

    def blocked(self, motion: Motion, k: int, t: float) -> str:
        if self.ahead_blocked(motion, k, t):
            return "lookahead"
        return "rest" if self.rest_blocked(motion, k, t) else ""


def run_timed(scene, start: np.ndarray, goal: np.ndarray, planner, config, t0: float, seed: int):
    """The timed control loop over ``scene`` (a :class:`kgp.simulate.scene.ArmScene`); returns an EpisodeResult."""
    from kgp.metrics import ee_path_length, joint_path_length
    from kgp.simulate.result import PLAN_FAILED, EpisodeResult, Replan, verdict
    from kgp.simulate.scene import initial_plan
    from kgp.simulate.scene import replan as replan_fn

    checker, dt = scene.checker, config.dt
    timed = TimedScene(scene, config)
    times, states, plan_ids, moving, contact = [t0], [start], [0], [False], [scene.first_blocked(start[None], np.array([t0])) is not None]
    replans: list = []
    retreats: list[float] = []
    initial_s = math.nan

    def result(status, reason, reached_s=math.nan):
        executed = np.asarray(states)
        return EpisodeResult(
            planner=getattr(planner, "name", type(planner).__name__), replan=config.replan, status=status,
            reason=reason, t0=t0, time_to_goal_s=reached_s, times=np.asarray(times), configurations=executed,
            plan_ids=np.asarray(plan_ids, dtype=int), moving=np.asarray(moving, dtype=bool),
            contact_ticks=np.asarray(contact, dtype=bool), replans=tuple(replans), initial_plan_s=initial_s,
            path_cost_m=ee_path_length(executed, checker.workspace.base, robot=checker.robot), joint_path_rad=joint_path_length(executed),
            retreats=tuple(retreats),
        )

    motion, k, plan_id = Motion.rest(start), 0, 0
    trail = [start]  # the executed path's corners: where a retreat can go back to
    ticks = max(1, math.ceil(config.time_limit_s / dt - 1e-9))
    for tick in range(1, ticks + 1):
        t = t0 + (tick - 1) * dt
        q = motion.positions[k]
        if math.isnan(initial_s):
            first, initial_s = initial_plan(scene, planner, start, goal, q, t, config, seed)
            if first is not None:
                if not first.success:
                    return result(PLAN_FAILED, f"initial plan {first.status}: {first.reason}")
                motion, k = Motion.of_path(np.asarray(first.waypoints, dtype=float), timed.limits, timed.rate), 0
        hold_at = None if not math.isnan(initial_s) else k
        at_goal = k == len(motion) - 1 and np.array_equal(motion.positions[-1], goal)
        if config.replan and not math.isnan(initial_s) and not at_goal:
            # a motion that ends short of the goal (after a hold) needs a new path as much as a blocked one
            blocked = timed.blocked(motion, k, t) or ("rest" if k == len(motion) - 1 else "")
            if blocked:
                stop = brake(motion, k, timed.limits, timed.rate)
                q_stop = stop.positions[-1]
                # the new path starts when the robot has come to rest: plan against the arm then
                t_rest = t + (len(stop) - 1) / timed.rate
                at_rest = scene.at(t_rest)
                if at_rest.is_valid(goal) and at_rest.is_valid(q_stop):
                    began = time.perf_counter()
                    old = np.vstack([q_stop, motion.waypoints[motion.segment(k):]]) if k < len(motion) - 1 else q_stop[None]
                    fresh, scope = replan_fn(scene, planner, q_stop, old, goal, t_rest, config, seed + len(replans) + 1)
                    replans.append(Replan(time_s=t, latency_s=time.perf_counter() - began, success=fresh is not None, scope=scope))
                    if fresh is not None:
                        candidate = stop.then(Motion.of_path(fresh, timed.limits, timed.rate))
                        motion, k, plan_id = candidate, 0, plan_id + 1
                        blocked = timed.blocked(motion, 0, t)
                if blocked == "lookahead":
                    # brake and hold unless the arm comes at the stop too; then keep going
                    stop = brake(motion, k, timed.limits, timed.rate)
                    keep = motion.path_from(k)
                    held = stop.then(Motion.of_path(np.vstack([stop.positions[-1], keep[1:]]), timed.limits, timed.rate)) \
                        if len(keep) > 1 else stop
                    hold = timed.first_contact(held, 0, t, hold_at=len(stop) - 1)
                    if hold == math.inf:
                        motion, k, hold_at = held, 0, len(stop) - 1
                    else:
                        # The arm comes at the robot wherever it stops. Go back the way it came
                        # (checked path), brake first, and wait there, if that is clear; else
                        # take whichever of holding, going back and going on meets the arm latest.
                        options = [(hold, 2, held, len(stop) - 1, False)]
                        if config.retreat_rad > 0:
                            way_back = back_along(trail + [motion.positions[k]], stop.positions[-1], config.retreat_rad)
                            if len(way_back) > 1:
                                retreat = stop.then(Motion.of_path(way_back, timed.limits, timed.rate))
                                options.append((timed.first_contact(retreat, 0, t, hold_at=len(retreat) - 1), 1, retreat,
                                                len(retreat) - 1, True))
                        options.append((timed.first_contact(motion, k, t), 0, motion, None, False))
                        _, _, chosen, chosen_hold, back = max(options, key=lambda option: option[:2])
                        if chosen is not motion:
                            motion, k, hold_at = chosen, 0, chosen_hold
                        if back:
                            plan_id += 1
                            retreats.append(t)
        end = len(motion) - 1 if hold_at is None else hold_at
        before = k
        k = min(k + timed.per_tick, end) if k <= end else k
        passed = [i for i in motion.stops if before < i <= k]
        if passed or (k > before and before == 0 and trail and np.any(trail[-1] != motion.positions[0])):
            # corners of the executed path: the start of a new motion, and each waypoint reached
            if before == 0 and np.any(trail[-1] != motion.positions[0]):
                trail.append(motion.positions[0])
            trail.extend(motion.positions[i] for i in passed)
        executed = motion.positions[before + 1:k + 1] if k > before else motion.positions[k:k + 1]
        offsets = (np.arange(before + 1, k + 1) - before) / timed.rate if k > before else np.array([dt])
        touched = scene.first_blocked(executed, t + offsets) is not None
        times.append(t0 + tick * dt)
        states.append(motion.positions[k])
        plan_ids.append(plan_id)
        moving.append(k > before and bool(np.any(motion.positions[before] != motion.positions[k])))
        contact.append(touched)
        if not math.isnan(initial_s) and k == len(motion) - 1 and np.array_equal(motion.positions[-1], goal):
            return verdict(result, contact, initial_s, config, reached_s=tick * dt)
    return verdict(result, contact, initial_s, config)
