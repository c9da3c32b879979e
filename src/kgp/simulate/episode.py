"""One episode: the robot executes a plan while the worker's arm moves, re-planning when needed.

Paper section V-B: the robot plans an initial motion and keeps checking
whether it must re-plan to avoid the worker's moving arm. The loop here, in
simulated time at ``rate_hz`` (see docs/simulate.md):

1. Plan from the start to the goal with the arm where it is at ``t0``; while
   the arm is on the goal (or the start) no path exists, so the robot waits
   for it to leave, tick by tick, before planning. A failed initial plan
   ends the episode (``plan-failed``).
2. At every tick ``t`` the arm is at ``motion.at(t)``. Unless re-planning is
   off, the rest of the path is checked: the stretch the robot will traverse
   in the next ``lookahead_s`` against the arm at the matching times, the rest
   against the arm now. If a collision is coming, the planner re-plans from
   the current configuration with the arm in place (its checker sees the arm
   at ``motion.at(t)``): first locally (``rejoin``), to the first point of the
   path past the blocked stretch, keeping the rest of the path; if that fails,
   to the goal, within what is left of ``replan_time_s``. A new path is taken if the planner
   solves; the robot moves along it if its look-ahead is clear, else holds
   position if holding is clear over the look-ahead. A failed re-plan holds
   the robot where the look-ahead is blocked (and keeps it moving where only
   the far part of the path is); the next tick tries again. While the arm
   is on the goal or on the robot itself no path can exist, so the planner
   is not asked: the robot waits (or keeps going, as above).
3. The robot moves along its path by ``speed_rad_s / rate_hz`` of arc length
   in the max-norm of joint space, so no joint moves faster than
   ``speed_rad_s``; waypoints are passed through without stopping.
4. Contact: the executed step, densified at the checker's resolution, is
   checked against the arm interpolated at the matching times. A contact
   does not stop the episode (the simulated arm is kinematic and the robot
   in the paper's baseline "blindly pushes" it); every tick with a contact is
   counted and the episode cannot succeed.

Planning takes no simulated time: the loop is deterministic given its seed,
whatever the machine; the wall-clock latency of every planner call is
recorded instead, to check it against the control period.

Success: the goal is reached, exactly, with no contact, within ``episode_time_s``.
"""


from __future__ import annotations

import math
import time

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.result import Planner
from kgp.errors import InputError
from kgp.human.motion import HumanMotion
from kgp.robot.metrics import ee_path_length, joint_path_length
from kgp.simulate.config import SimulationConfig
from kgp.simulate.path import advance, sample_along
from kgp.simulate.result import COLLISION, PLAN_FAILED, REACHED, STATUSES, TIMEOUT, EpisodeResult, Replan, verdict
from kgp.simulate.scene import ArmScene, initial_plan, replan
from kgp.simulate.timed import run_timed

__all__ = [  # the loop, and what it is made of under the names it had when it was all here
    "COLLISION", "PLAN_FAILED", "REACHED", "STATUSES", "TIMEOUT", "EpisodeResult", "Replan", "SimulationConfig",
    "advance", "sample_along", "simulate",
]


def simulate(checker: CollisionChecker, motion: HumanMotion, start, goal, planner: Planner,
             config: SimulationConfig | None = None, t0: float = 0.0, seed: int = 0) -> EpisodeResult:
    """Run one episode from ``start`` to ``goal`` ((6,) [rad]) with the arm following ``motion`` from ``t0`` [s].

    ``checker`` must have the worker's arm (a workspace with a ``human``
    section); it is not changed (every check gets the arm's pose of its
    instant as a value). ``seed`` seeds the planner calls (``seed + i`` for
    the ``i``-th).
    """
    config = config or SimulationConfig()
    if not checker.has_human:
        raise InputError(f"{checker.workspace.name} has no human section; simulating needs the worker's arm")
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    scene = ArmScene(checker, motion)
    if config.timed:
        return run_timed(scene, start, goal, planner, config, float(t0), seed)
    return _run(scene, start, goal, planner, config, float(t0), seed)


def _run(scene: ArmScene, start: np.ndarray, goal: np.ndarray, planner: Planner, config: SimulationConfig,
         t0: float, seed: int) -> EpisodeResult:
    checker, dt = scene.checker, config.dt
    name = getattr(planner, "name", type(planner).__name__)
    times, states, plan_ids, moving, contact = [t0], [start], [0], [False], [scene.first_blocked(start[None], np.array([t0])) is not None]
    replans: list[Replan] = []
    initial_s = math.nan

    def result(status: str, reason: str, reached_s: float = math.nan) -> EpisodeResult:
        executed = np.asarray(states)
        return EpisodeResult(
            planner=name, replan=config.replan, status=status, reason=reason, t0=t0, time_to_goal_s=reached_s,
            times=np.asarray(times), configurations=executed, plan_ids=np.asarray(plan_ids, dtype=int),
            moving=np.asarray(moving, dtype=bool), contact_ticks=np.asarray(contact, dtype=bool),
            replans=tuple(replans), initial_plan_s=initial_s,
            path_cost_m=ee_path_length(executed, checker.workspace.base, robot=checker.robot), joint_path_rad=joint_path_length(executed),
        )

    path, plan_id = start[None], 0  # no plan yet: hold at the start
    ticks = max(1, math.ceil(config.episode_time_s / dt - 1e-9))
    step = config.speed_rad_s * dt
    for tick in range(1, ticks + 1):
        t = t0 + (tick - 1) * dt
        q = path[0]
        if math.isnan(initial_s):
            first, initial_s = initial_plan(scene, planner, start, goal, q, t, config, seed)
            if first is not None:
                if not first.success:
                    return result(PLAN_FAILED, f"initial plan {first.status}: {first.reason}")
                path = np.asarray(first.waypoints, dtype=float)
        move = True
        if config.replan and not math.isnan(initial_s):
            blocked = scene.path_blocked(path, t, config)
            if blocked:
                now = scene.at(t)
                # with the arm on the goal or on the robot no path exists now: wait instead of asking
                if now.is_valid(goal) and now.is_valid(q):
                    began = time.perf_counter()
                    fresh, scope = replan(scene, planner, q, path, goal, t, config, seed + len(replans) + 1)
                    replans.append(Replan(time_s=t, latency_s=time.perf_counter() - began, success=fresh is not None,
                                          scope=scope))
                    if fresh is not None:
                        path, plan_id = fresh, plan_id + 1
                        blocked = scene.path_blocked(path, t, config)
                # hold where the arm is coming at the path (unless it is coming at the robot anyway);
                # only the far part blocked: keep going, the next ticks re-plan again
                move = blocked != "lookahead" or scene.hold_blocked(q, t, config)
        if math.isnan(initial_s):
            move = False
        if move:
            path = advance(path, step)
        done = len(path) == 1 and not math.isnan(initial_s)
        executed, _ = sample_along(np.stack([q, path[0]]), checker.resolution)
        if not len(executed):  # held still: the configuration at the tick's end
            executed = path[:1]
        fractions = np.linspace(0.0, 1.0, len(executed) + 1)[1:]
        touched = scene.first_blocked(executed, t + dt * fractions) is not None
        times.append(t0 + tick * dt)
        states.append(path[0])
        plan_ids.append(plan_id)
        moving.append(move)
        contact.append(touched)
        if done:
            return verdict(result, contact, initial_s, config, reached_s=tick * dt)
    return verdict(result, contact, initial_s, config)
