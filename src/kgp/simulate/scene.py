"""The robot's path against the worker's moving arm, and planning around it.

:class:`ArmScene` pairs a checker with the arm's motion: the arm is a value passed to
the checker at each instant (:meth:`kgp.collision.CollisionChecker.with_human`, or one
pose per state with :meth:`~kgp.collision.CollisionChecker.first_invalid_among`), so
nothing is set and restored. :func:`initial_plan` and :func:`replan` are the planner
calls both control loops make (constant speed, :mod:`kgp.simulate.episode`; timed,
:mod:`kgp.simulate.timed`).
"""

from __future__ import annotations

import math
import time

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.result import Planner
from kgp.human.motion import HumanMotion
from kgp.simulate.config import SimulationConfig
from kgp.simulate.path import advance, sample_along

#: Share of a re-plan's budget kept for the planners' own end-to-end validation of what they return.
VALIDATION_SHARE = 0.2


class ArmScene:
    """The checker with the arm following ``motion``: validity of states at given times.

    Args:
        checker: the workspace's checker (its workspace has a ``human`` section); the pose it
            sees itself is not used, every check puts the arm where ``motion`` has it then.
        motion: the arm's joints over time.
    """

    def __init__(self, checker: CollisionChecker, motion: HumanMotion) -> None:
        from kgp.simulate.separation import Separation

        self.checker = checker
        self.motion = motion
        # the fast checker's distances answer a state against its own pose in one batch (valid_among)
        self.separation = Separation(checker) if checker.kernel_scene() is not None else None

    def at(self, t: float) -> CollisionChecker:
        """The checker with the arm where it is at motion time ``t`` [s]."""
        return self.checker.with_human(self.motion.at(t))

    def valid_each(self, states: np.ndarray, times: np.ndarray) -> np.ndarray:
        """Whether each of ``states`` (M, 6) is valid with the arm where it is at its time (``times`` (M,)); (M,) bool."""
        from kgp.simulate.separation import valid_among

        return valid_among(self.checker, self.separation, states, self.motion.at(np.asarray(times, dtype=float)))

    def first_blocked(self, states: np.ndarray, times: np.ndarray) -> int | None:
        """Index of the first of ``states`` (M, 6) in collision with the arm at ``times`` (M,); None if all are clear."""
        from kgp.simulate.separation import first_invalid

        if len(states) == 0:
            return None
        return first_invalid(self.valid_each(states, times))

    def first_reached(self, states: np.ndarray, times: np.ndarray) -> int | None:
        """Where the arm can be is where it is: :meth:`first_blocked` (the known prediction,
        :mod:`kgp.simulate.prediction`)."""
        return self.first_blocked(states, times)

    def observe(self, t: float) -> None:
        """The known prediction senses nothing: the motion is known."""

    def speed_scale(self, q: np.ndarray, limits, dt: float) -> float:
        """The known prediction never slows the robot: 1."""
        return 1.0

    def path_blocked(self, path: np.ndarray, t: float, config: SimulationConfig) -> str:
        """Where ``path`` (from the robot's configuration now, ``t``) collides: ``lookahead``, ``rest`` or ``""``.

        The stretch covered in the next ``lookahead_s`` is checked state by
        state against the arm at the times the robot gets there; the rest of
        the path against the arm now.
        """
        horizon = config.speed_rad_s * config.lookahead_s
        states, distances = sample_along(path, self.checker.resolution, until=horizon)
        if self.first_blocked(states, t + distances / config.speed_rad_s) is not None:
            return "lookahead"
        rest = advance(path, horizon)
        if len(rest) > 1:
            now = self.at(t)
            if any(not now.is_motion_valid(a, b) for a, b in zip(rest[:-1], rest[1:])):
                return "rest"
        return ""

    def rejoin(self, path: np.ndarray, t: float, config: SimulationConfig) -> np.ndarray | None:
        """The rest of ``path`` from the first point past its first blocked stretch, or None.

        States are checked along the path (against the arm when the robot would
        get there within the look-ahead, the arm now beyond it, as in
        :meth:`path_blocked`); the rejoin point is the last of the first
        ``rejoin_clear_rad`` of clear path after the first blocked state. None
        when nothing is blocked or the path does not clear before its end.
        """
        horizon = config.speed_rad_s * config.lookahead_s
        states, distances = sample_along(path, self.checker.resolution)
        if not len(states):
            return None
        times = np.where(distances <= horizon, t + distances / config.speed_rad_s, t)
        poses = self.motion.at(times)
        need = max(1, math.ceil(config.rejoin_clear_rad / self.checker.resolution - 1e-9))
        blocked, run = False, 0
        for q, pose, distance in zip(states, poses, distances):
            if self.checker.first_invalid_among(q[None], pose[None]) is not None:
                blocked, run = True, 0
            elif blocked:
                run += 1
                if run >= need:
                    rest = advance(path, float(distance))
                    return rest if len(rest) > 1 else None
        return None

    def hold_blocked(self, q: np.ndarray, t: float, config: SimulationConfig) -> bool:
        """Whether the arm reaches ``q`` within the look-ahead if the robot stays there."""
        ticks = t + np.arange(1, max(1, math.ceil(config.lookahead_s / config.dt - 1e-9)) + 1) * config.dt
        return self.first_blocked(np.repeat(q[None], len(ticks), axis=0), ticks) is not None


def initial_plan(scene: ArmScene, planner: Planner, start, goal, q, t: float, config: SimulationConfig, seed):
    """The first plan, made once the worker's arm at ``t`` leaves the start (``q``) and the goal free.

    Returns (the planner's result, its wall time [s]), or (None, nan) while the arm is on the
    goal or the start: there is no path now, so the robot waits for the arm to go before planning.
    """
    checker = scene.at(t)
    if not (checker.is_valid(goal) and checker.is_valid(q)):
        return None, math.nan
    began = time.perf_counter()
    first = planner.plan(checker, start, goal, time_limit=config.plan_time_s, seed=seed)
    return first, time.perf_counter() - began


def replan(scene: ArmScene, planner: Planner, q: np.ndarray, path: np.ndarray, goal: np.ndarray, t: float,
           config: SimulationConfig, seed: int) -> tuple[np.ndarray | None, str]:
    """A new path from ``q`` (the robot now) to ``goal`` around the arm at ``t``; (path or None, scope).

    With ``config.rejoin`` a short local plan to the point past the blocked
    stretch comes first (the rest of the old path is kept); the full plan to
    the goal gets what is left of the budget. Every planner call sees the arm
    at ``motion.at(t)``.
    """
    deadline = time.perf_counter() + config.replan_time_s
    # a planner's time limit excludes the end-to-end validation of the path it
    # returns: a fifth of the budget is kept for that
    deadline_planning = deadline - VALIDATION_SHARE * config.replan_time_s
    checker = scene.at(t)
    if config.rejoin:
        rest = scene.rejoin(path, t, config)
        if rest is not None and checker.is_valid(rest[0]):
            budget = min(config.rejoin_share * config.replan_time_s, deadline_planning - time.perf_counter())
            if budget > 0:
                local = planner.plan(checker, q, rest[0], time_limit=budget, seed=seed)
                if local.success:
                    # the local path ends bit for bit at rest[0]
                    return np.vstack([np.asarray(local.waypoints, dtype=float), rest[1:]]), "local"
    left = deadline_planning - time.perf_counter()
    if left <= 0:
        return None, "none"
    fresh = planner.plan(checker, q, goal, time_limit=left, seed=seed)
    return (np.asarray(fresh.waypoints, dtype=float), "full") if fresh.success else (None, "none")
