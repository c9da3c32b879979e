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
* The braking rule (re-planning robots only): the robot takes a tick's step only if from
  where it gets it could still brake to rest along its segment and stay there a tick
  without touching the arm, every sample of that checked against the arm at its own
  time; otherwise it brakes now, along the braking that was checked a tick earlier. So a
  moving robot never touches the arm (the arm's motion is known exactly here); a contact
  can only reach a robot at rest.
* Ways out: when the arm comes at the robot wherever it stops, it takes a short planned motion
  away from the arm (:mod:`kgp.simulate.waysout`) if one is clear; else it goes back the way it
  came or moves ``retreat_rad`` along one joint (either way), whichever meets the arm latest.
* What the robot knows of the arm is a prediction (:mod:`kgp.simulate.prediction`): ``known`` (the
  motion itself) or ``bounded`` (sensed, with the set the arm can reach at bounded speeds, which the
  braking rule keeps the robot out of). Contacts are always checked against the true motion.

The trajectory is sampled at a whole multiple of the control rate, at least
:data:`SAMPLE_RATE_HZ`; each tick advances that many samples, and every sample
executed is checked against the arm at its time.
"""

from __future__ import annotations

import math
import time

import numpy as np

from kgp.simulate.motion import SAMPLE_RATE_HZ, Motion, back_along, brake, resolution_picks, stopping_time
from kgp.trajectory import Limits, arrival_times


class TimedScene:
    """Look-ahead checks of a timed motion against the arm's motion (wraps a :class:`kgp.simulate.scene.ArmScene`)."""

    def __init__(self, scene, config) -> None:
        self.scene = scene
        self.config = config
        self.limits = Limits.of(scene.checker.robot, config.velocity_scale, config.acceleration_scale)
        self.per_tick = max(1, math.ceil(SAMPLE_RATE_HZ / config.rate_hz - 1e-9))
        self.rate = config.rate_hz * self.per_tick

    def window(self, motion: Motion, k: int) -> int:
        """Samples checked ahead of ``k``: the look-ahead, at least the stopping time plus one tick."""
        horizon = max(self.config.lookahead_s, stopping_time(motion, k, self.limits) + self.config.dt)
        return max(1, math.ceil(horizon * self.rate - 1e-9))

    def _checked(self, positions: np.ndarray) -> np.ndarray:
        """Indices of ``positions`` to check: one every checker resolution of travel, and the last."""
        return resolution_picks(np.ascontiguousarray(positions, dtype=float), float(self.scene.checker.resolution))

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

    # -- the braking rule --------------------------------------------------------------------
    def way_to_stop(self, motion: Motion, k: int, k_next: int, t: float) -> bool:
        """Whether the robot, after this tick's samples ``k + 1 .. k_next`` of ``motion`` (from time
        ``t``), can still brake to rest along its segment and stay there for one tick without
        touching the arm: every sample of that, each against the arm at its own time.

        The loop moves only while this holds, so the braking from where the robot is was
        itself checked a tick earlier: braking from any moving state is collision-free, and a
        contact can only reach a robot at rest.
        """
        stop = brake(motion, k_next, self.limits, self.rate)
        states = np.vstack([motion.positions[k + 1:k_next + 1], stop.positions[1:],
                            np.repeat(stop.positions[-1:], self.per_tick, axis=0)])
        return self.scene.first_reached(states, t + np.arange(1, len(states) + 1) / self.rate) is None

    # -- what a re-plan asks (:func:`kgp.simulate.scene.replan` calls it with this scene) -----
    @property
    def checker(self):
        return self.scene.checker

    @property
    def motion(self):
        return self.scene.motion

    def at(self, t: float):
        """The checker with the arm where it is at motion time ``t`` [s]."""
        return self.scene.at(t)

    def rejoin(self, path: np.ndarray, t: float, config) -> np.ndarray | None:
        """The rest of ``path`` from the first point past its first blocked stretch, or None; the
        timed counterpart of :meth:`kgp.simulate.scene.ArmScene.rejoin`.

        The robot starts at rest on ``path[0]`` at ``t``. States every checker resolution along
        the path are checked against the arm when the timed motion would get there (from rest,
        stopping at each waypoint) within the look-ahead, in one pass, and against the arm at
        ``t`` beyond it, in one batch. The rejoin point is the last state of the first
        ``rejoin_clear_rad`` of clear path after the first blocked state; None when nothing is
        blocked or the path does not clear before its end.
        """
        from kgp.simulate.path import advance, sample_along

        resolution = self.scene.checker.resolution
        states, distances = sample_along(path, resolution)
        if not len(states):
            return None
        after = arrival_times(path, distances, self.limits)
        ahead = int(np.searchsorted(after, config.lookahead_s, side="right"))  # times rise along the path
        valid = np.empty(len(states), dtype=bool)
        valid[:ahead] = self._valid_each(states[:ahead], t + after[:ahead])
        valid[ahead:] = self.scene.at(t).is_valid_batch(states[ahead:])
        blocked = np.flatnonzero(~valid)
        need = max(1, math.ceil(config.rejoin_clear_rad / resolution - 1e-9))
        if not len(blocked) or len(states) - blocked[0] - 1 < need:
            return None
        # the first state after the first blocked one that ends `need` clear states in a row
        clear = np.concatenate([[0], np.cumsum(valid[blocked[0] + 1:])])
        runs = np.flatnonzero(clear[need:] - clear[:-need] == need)
        if not len(runs):
            return None
        rest = advance(path, float(distances[blocked[0] + runs[0] + need]))
        return rest if len(rest) > 1 else None

    def _valid_each(self, states: np.ndarray, times: np.ndarray) -> np.ndarray:
        """Validity of each of ``states`` (M, 6) with the arm at its own time (M,); (M,) bool."""
        return self.scene.valid_each(states, times)


def run_timed(scene, start: np.ndarray, goal: np.ndarray, planner, config, t0: float, seed: int):
    """The timed control loop over ``scene`` (a :class:`kgp.simulate.scene.ArmScene`, the truth), deciding
    by ``config.prediction``; returns an EpisodeResult."""
    return _TimedRun(scene, start, goal, planner, config, t0, seed).run()


class _TimedRun:
    """One timed episode: the robot's motion, what it did tick by tick, and the decisions of each tick."""

    def __init__(self, scene, start: np.ndarray, goal: np.ndarray, planner, config, t0: float, seed: int) -> None:
        from kgp.simulate.escape import WayOutLedger
        from kgp.simulate.prediction import make_prediction
        from kgp.simulate.separation import Separation

        # the truth (contacts, the separation kept) and what the robot decides by (the prediction)
        self.truth, self.scene = scene, make_prediction(scene, config, seed)
        self.timed = TimedScene(self.scene, config)
        self.separation = Separation(scene.checker) if scene.checker.kernel_scene() is not None else None
        self.min_separation = self._separation(start[None], np.array([t0]))
        self.cornered: list[float] = []
        self.start, self.goal, self.planner, self.config, self.t0, self.seed = start, goal, planner, config, t0, seed
        self.motion, self.k, self.hold_at, self.plan_id = Motion.rest(start), 0, None, 0
        self.trail = [start]  # the executed path's corners: where a retreat can go back to
        self.times, self.states, self.plan_ids, self.moving = [t0], [start], [0], [False]
        self.contact = [scene.first_blocked(start[None], np.array([t0])) is not None]  # the truth
        self.replans: list = []
        self.retreats: list[float] = []
        self.ledger, self.escaping = WayOutLedger(), None  # ways out counted once left along (escape.py)
        self.initial_s = math.nan

    def _separation(self, states: np.ndarray, times: np.ndarray) -> float:
        """Smallest distance [m] from ``states`` to the true arm at ``times``; NaN without the fast checker."""
        if self.separation is None:
            return math.nan
        return float(self.separation.to_poses(states, self.truth.motion.at(times)).min())

    def result(self, status: str, reason: str, reached_s: float = math.nan):
        from kgp.robot.metrics import ee_path_length, joint_path_length
        from kgp.simulate.result import EpisodeResult

        executed, checker = np.asarray(self.states), self.truth.checker
        return EpisodeResult(
            planner=getattr(self.planner, "name", type(self.planner).__name__), replan=self.config.replan,
            status=status, reason=reason, t0=self.t0, time_to_goal_s=reached_s, times=np.asarray(self.times),
            configurations=executed, plan_ids=np.asarray(self.plan_ids, dtype=int),
            moving=np.asarray(self.moving, dtype=bool), contact_ticks=np.asarray(self.contact, dtype=bool),
            replans=tuple(self.replans), initial_plan_s=self.initial_s,
            path_cost_m=ee_path_length(executed, checker.workspace.base, robot=checker.robot),
            joint_path_rad=joint_path_length(executed), retreats=tuple(self.retreats),
            min_separation_m=self.min_separation, cornered=tuple(self.cornered),
        )

    def at_goal(self) -> bool:
        return self.k == len(self.motion) - 1 and np.array_equal(self.motion.positions[-1], self.goal)

    def run(self):
        from kgp.simulate.escape import leave_before_trap
        from kgp.simulate.result import PLAN_FAILED, verdict
        from kgp.simulate.scene import initial_plan

        config = self.config
        ticks = max(1, math.ceil(config.episode_time_s / config.dt - 1e-9))
        for tick in range(1, ticks + 1):
            t = self.t0 + (tick - 1) * config.dt
            self.scene.observe(t)
            if math.isnan(self.initial_s):
                q = self.motion.positions[self.k]
                first, self.initial_s = initial_plan(self.scene, self.planner, self.start, self.goal, q, t, config, self.seed)
                if first is not None:
                    if not first.success:
                        return self.result(PLAN_FAILED, f"initial plan {first.status}: {first.reason}")
                    self.motion, self.k = self._timed(np.asarray(first.waypoints, dtype=float)), 0
            planned = not math.isnan(self.initial_s)
            self.hold_at = None if planned else self.k
            if config.replan and planned:
                if not self.at_goal():
                    self._react(t)
                    leave_before_trap(self, t)
                self._keep_a_way_to_stop(t)
            self._step(t)
            self.ledger.settle(self)
            if planned and self.at_goal():
                self.ledger.settle(self, final=True)
                return verdict(self.result, self.contact, self.initial_s, config, reached_s=tick * config.dt)
        self.ledger.settle(self, final=True)
        return verdict(self.result, self.contact, self.initial_s, config)

    def _timed(self, path: np.ndarray) -> Motion:
        """``path`` timed from rest, at the velocity limit the prediction allows where the robot is now
        (the bounded prediction slows the robot near the arm; the known one never)."""
        scale = self.scene.speed_scale(self.motion.positions[self.k], self.timed.limits, self.config.dt)
        limits = self.timed.limits if scale >= 1.0 else Limits.of(self.scene.checker.robot, self.config.velocity_scale * scale,
                                                                  self.config.acceleration_scale)
        return Motion.of_path(path, limits, self.timed.rate)

    def _react(self, t: float) -> None:
        """Re-plan when the path is blocked (or ends short of the goal), then hold, retreat or go on."""
        from kgp.simulate.result import Replan
        from kgp.simulate.scene import replan

        motion, k, timed = self.motion, self.k, self.timed
        blocked = timed.blocked(motion, k, t) or ("rest" if k == len(motion) - 1 else "")
        if not blocked:
            return
        stop = brake(motion, k, timed.limits, timed.rate)
        q_stop = stop.positions[-1]
        # the new path starts when the robot has come to rest: plan against the arm then
        t_rest = t + (len(stop) - 1) / timed.rate
        at_rest = self.scene.at(t_rest)
        if at_rest.is_valid(self.goal) and at_rest.is_valid(q_stop):
            began = time.perf_counter()
            old = np.vstack([q_stop, motion.waypoints[motion.segment(k):]]) if k < len(motion) - 1 else q_stop[None]
            fresh, scope = replan(timed, self.planner, q_stop, old, self.goal, t_rest, self.config,
                                  self.seed + len(self.replans) + 1)
            self.replans.append(Replan(time_s=t, latency_s=time.perf_counter() - began, success=fresh is not None,
                                       scope=scope))
            if fresh is not None:
                self.motion, self.k, self.plan_id = stop.then(self._timed(fresh)), 0, self.plan_id + 1
                blocked = timed.blocked(self.motion, 0, t)
        if blocked == "lookahead" or self.k == len(self.motion) - 1:
            # the way ahead is blocked, or the robot waits at the end of its motion: the arm may come at it
            self._avoid(t)

    def _held(self) -> tuple[Motion, Motion]:
        """(braking to rest from where the robot is, then the rest of its path from there; the braking alone)."""
        stop = brake(self.motion, self.k, self.timed.limits, self.timed.rate)
        keep = self.motion.path_from(self.k)
        held = stop.then(self._timed(np.vstack([stop.positions[-1], keep[1:]]))) if len(keep) > 1 else stop
        return held, stop

    def _avoid(self, t: float) -> None:
        """The look-ahead is blocked (or the robot waits at the end of its motion): brake and hold,
        unless the arm comes at the stop too.

        Then, braking first, take a planned way out (:func:`kgp.simulate.waysout.planned_way_out`) if
        one is clear; else go back the way the robot came (checked path) or ``retreat_rad`` along one
        joint (:func:`kgp.simulate.waysout.joint_moves`), and wait there, whichever is clear of the arm
        over the look-ahead; else take whichever of holding, going back, moving away and going on
        meets the arm latest (on a tie in that order; the tick is recorded in ``cornered``). The braking rule still stops the robot before it can touch the
        arm while moving.
        """
        timed = self.timed
        held, stop = self._held()
        stop_at = len(stop) - 1
        hold = timed.first_contact(held, 0, t, hold_at=stop_at)
        if hold == math.inf:
            self.motion, self.k, self.hold_at = held, 0, stop_at
            return
        options = [(hold, 2, held, stop_at, False)]
        if self.config.retreat_rad > 0:
            from kgp.simulate.waysout import joint_moves, planned_way_out

            # touching the predicted arm already, no way out can be clear of it: not asked
            planned = planned_way_out(self, stop, t) if hold > 1.5 / timed.rate else None
            if planned is not None:
                self.motion, self.k, self.hold_at = planned, 0, len(planned) - 1
                self.plan_id += 1
                self.retreats.append(t)
                self.escaping = planned
                self.ledger.taken(len(self.replans) - 1, planned, stop_at, t)
                return
            way_back = back_along(self.trail + [self.motion.positions[self.k]], stop.positions[-1],
                                  self.config.retreat_rad)
            if len(way_back) > 1:
                retreat = stop.then(self._timed(way_back))
                options.append((timed.first_contact(retreat, 0, t, hold_at=len(retreat) - 1), 1, retreat,
                                len(retreat) - 1, True))
            options += [(timed.first_contact(away, 0, t, hold_at=len(away) - 1), 0.5, away, len(away) - 1, True)
                        for away in joint_moves(self, stop)]
        options.append((timed.first_contact(self.motion, self.k, t), 0, self.motion, None, False))
        meets, _, chosen, chosen_hold, back = max(options, key=lambda option: option[:2])
        if meets < math.inf:
            self.cornered.append(t)  # no way out is clear of the arm: the latest contact is taken
        if chosen is not self.motion:
            self.motion, self.k, self.hold_at = chosen, 0, chosen_hold
        if back:
            self.plan_id += 1
            self.retreats.append(t)
            self.ledger.taken(None, chosen, stop_at, t)

    def _end(self) -> int:
        return len(self.motion) - 1 if self.hold_at is None else self.hold_at

    def _keep_a_way_to_stop(self, t: float) -> None:
        """The braking rule: move this tick only if the robot can still stop without contact after it;
        otherwise brake now (that braking was checked a tick ago) and hold."""
        k_next = min(self.k + self.timed.per_tick, self._end())
        if k_next <= self.k or self.timed.way_to_stop(self.motion, self.k, k_next, t):
            return
        if not np.any(self.motion.velocities[self.k]):
            self.hold_at = self.k  # at rest: stay
            return
        self.motion, stop = self._held()
        self.k, self.hold_at = 0, len(stop) - 1

    def _step(self, t: float) -> None:
        """Advance one tick along the motion; every sample of the tick (the robot at rest for those
        after it stops) is checked against the arm at its own time."""
        motion, timed, before = self.motion, self.timed, self.k
        k = min(before + timed.per_tick, self._end()) if before <= self._end() else before
        passed = [i for i in motion.stops if before < i <= k]
        if passed or (k > before and before == 0 and np.any(self.trail[-1] != motion.positions[0])):
            # corners of the executed path: the start of a new motion, and each waypoint reached
            if before == 0 and np.any(self.trail[-1] != motion.positions[0]):
                self.trail.append(motion.positions[0])
            self.trail.extend(motion.positions[i] for i in passed)
        executed = np.vstack([motion.positions[before + 1:k + 1],
                              np.repeat(motion.positions[k:k + 1], timed.per_tick - (k - before), axis=0)])
        times = t + np.arange(1, timed.per_tick + 1) / timed.rate
        touched = self.truth.first_blocked(executed, times) is not None
        self.min_separation = min(self.min_separation, self._separation(executed, times))
        self.k = k
        self.times.append(t + self.config.dt)
        self.states.append(motion.positions[k])
        self.plan_ids.append(self.plan_id)
        self.moving.append(k > before and bool(np.any(motion.positions[before] != motion.positions[k])))
        self.contact.append(touched)
