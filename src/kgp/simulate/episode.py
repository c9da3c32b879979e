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

Success: the goal is reached, exactly, with no contact, within ``time_limit_s``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.human import HumanMotion
from kgp.metrics import ee_path_length, joint_path_length
from kgp.planner.base import Planner

#: Episode statuses; only ``reached`` is a success.
REACHED, COLLISION, TIMEOUT, PLAN_FAILED = "reached", "collision", "timeout", "plan-failed"
STATUSES = (REACHED, COLLISION, TIMEOUT, PLAN_FAILED)


@dataclass(frozen=True)
class SimulationConfig:
    """The control loop's settings.

    Attributes:
        rate_hz: control rate [Hz]: one tick every ``1 / rate_hz`` s.
        speed_rad_s: largest speed of any joint [rad/s].
        lookahead_s: how far ahead [s] the path is checked against the arm's motion.
        time_limit_s: simulated time [s] after ``t0`` by which the goal must be reached.
        plan_time_s: wall-clock budget [s] of the initial plan.
        replan_time_s: wall-clock budget [s] of each re-plan (all its planner calls).
        replan: re-plan when a collision is coming; False follows the first plan blindly.
        rejoin: re-plan locally first: from the robot to the first point of its path
            past the blocked stretch (``rejoin_clear_rad`` of clear path after it),
            keeping the rest, with ``rejoin_share`` of the budget; the full re-plan to
            the goal gets what is left when that fails. False: always the full re-plan.
        rejoin_clear_rad: how much clear path [rad] must follow the blocked stretch
            where the local re-plan rejoins it.
        rejoin_share: the local re-plan's share of ``replan_time_s``.
        timed: follow the timed trajectory of each path (:mod:`kgp.simulate.timed`):
            accelerations within the limits, a stop at every waypoint, braking before a
            re-plan; ``speed_rad_s`` is then unused.
        velocity_scale, acceleration_scale: with ``timed``, fractions in (0, 1] of the
            UR5e's joint limits (pi rad/s, 5 rad/s^2).
        retreat_rad: with ``timed``, when the arm comes at the robot and neither going on,
            a re-plan nor stopping is clear, go back this far [rad] along the executed
            path (0: never).
    """

    rate_hz: float = 30.0
    speed_rad_s: float = 1.0
    lookahead_s: float = 0.5
    time_limit_s: float = 30.0
    plan_time_s: float = 1.0
    replan_time_s: float = 0.04
    replan: bool = True
    rejoin: bool = True
    rejoin_clear_rad: float = 0.25
    rejoin_share: float = 0.6
    timed: bool = False
    velocity_scale: float = 1.0
    acceleration_scale: float = 1.0
    retreat_rad: float = 0.5

    def __post_init__(self) -> None:
        for name, lo, hi in (("rate_hz", 1.0, 1000.0), ("speed_rad_s", 1e-3, 10.0), ("lookahead_s", 0.0, 10.0),
                             ("time_limit_s", 1e-3, 3600.0), ("plan_time_s", 1e-3, 600.0), ("replan_time_s", 1e-3, 600.0),
                             ("rejoin_clear_rad", 0.0, 10.0), ("rejoin_share", 0.05, 1.0),
                             ("velocity_scale", 1e-3, 1.0), ("acceleration_scale", 1e-3, 1.0),
                             ("retreat_rad", 0.0, 10.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (lo <= value <= hi):
                raise InputError(f"{name} must be a number in [{lo:g}, {hi:g}], got {value!r}")
            object.__setattr__(self, name, float(value))
        object.__setattr__(self, "replan", bool(self.replan))
        object.__setattr__(self, "rejoin", bool(self.rejoin))
        object.__setattr__(self, "timed", bool(self.timed))

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return 1.0 / self.rate_hz

    def to_dict(self) -> dict:
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


@dataclass(frozen=True)
class Replan:
    """One planner call made during execution.

    Attributes:
        time_s: simulated time of the call [s] (motion time, like ``t0``).
        latency_s: wall-clock duration of the re-plan [s]: finding where to rejoin the
            path, every planner call it made and their own validation.
        success: whether it returned a path (a returned path is always taken).
        scope: ``local`` (a path to a point past the blocked stretch, the rest kept),
            ``full`` (a path to the goal), or ``none`` (failed).
    """

    time_s: float
    latency_s: float
    success: bool
    scope: str = "full"


@dataclass(frozen=True, eq=False)
class EpisodeResult:
    """What one episode did.

    Attributes:
        planner: the planner's registry name.
        replan: whether re-planning was on.
        status: ``reached``, ``collision``, ``timeout`` or ``plan-failed``.
        reason: a short note on why it is not ``reached`` (empty when it is).
        t0: motion time [s] at which the episode started.
        time_to_goal_s: simulated time [s] from ``t0`` to reaching the goal (with or without
            contact); NaN if the robot never got there.
        times: tick times [s] (K,), motion time, starting at ``t0``.
        configurations: robot configuration at each tick [rad] (K, 6).
        plan_ids: which plan the robot was following at each tick (K,): 0 the
            initial one, ``i`` the ``i``-th adopted re-plan.
        moving: whether the robot moved during the tick that ends at each time (K,); False at index 0.
        contact_ticks: ticks (K,) bool where the robot touched something during the step ending there.
        replans: every planner call after the initial plan, in order.
        initial_plan_s: wall-clock time of the initial plan [s]; NaN if none was made (the arm
            kept the goal or the start blocked all along).
        path_cost_m: flange (tool0) path length of the executed motion [m].
        joint_path_rad: joint-space length of the executed motion [rad].
        retreats: simulated times [s] at which the robot went back along its path (timed only).
    """

    planner: str
    replan: bool
    status: str
    reason: str
    t0: float
    time_to_goal_s: float
    times: np.ndarray
    configurations: np.ndarray
    plan_ids: np.ndarray
    moving: np.ndarray
    contact_ticks: np.ndarray
    replans: tuple[Replan, ...]
    initial_plan_s: float
    path_cost_m: float
    joint_path_rad: float
    retreats: tuple[float, ...] = ()

    @property
    def success(self) -> bool:
        return self.status == REACHED

    @property
    def contacts(self) -> int:
        """Number of ticks with a contact."""
        return int(np.count_nonzero(self.contact_ticks))

    @property
    def first_contact_s(self) -> float:
        """Motion time [s] of the first tick with a contact; NaN if none."""
        hits = np.flatnonzero(self.contact_ticks)
        return float(self.times[hits[0]]) if len(hits) else math.nan

    @property
    def replan_latencies_s(self) -> np.ndarray:
        """Wall-clock latency of every re-plan [s] (R,)."""
        return np.array([r.latency_s for r in self.replans], dtype=float)

    @property
    def planning_latencies_s(self) -> np.ndarray:
        """The initial plan's latency (if one was made), then every re-plan's [s] (R + 1,) or (R,)."""
        first = [self.initial_plan_s] if math.isfinite(self.initial_plan_s) else []
        return np.concatenate([first, self.replan_latencies_s])


# --- following a path -------------------------------------------------------------------------
def _lengths(path: np.ndarray) -> np.ndarray:
    """Max-norm lengths [rad] of the segments of ``path`` (N, 6); (N - 1,)."""
    return np.max(np.abs(np.diff(path, axis=0)), axis=1) if len(path) > 1 else np.zeros(0)


def advance(path: np.ndarray, distance: float) -> np.ndarray:
    """``path`` (N, 6) after moving ``distance`` [rad] of max-norm arc length from ``path[0]``.

    Returns the remaining path, its first row the new configuration; once the
    end is reached, just the end (1, 6), bit for bit. Moving ``d`` of max-norm
    arc length changes no joint by more than ``d``, corners included.
    """
    for i, length in enumerate(_lengths(path)):
        if distance < length:
            q = path[i] + (path[i + 1] - path[i]) * (distance / length)
            return np.vstack([q, path[i + 1:]])
        distance -= length
    return path[-1:].copy()


def sample_along(path: np.ndarray, step: float, until: float = math.inf) -> tuple[np.ndarray, np.ndarray]:
    """States along ``path`` every ``step`` [rad] of max-norm arc length, from ``path[0]`` (excluded)
    to arc length ``until`` or the end (included); returns (states (M, 6), arc lengths (M,))."""
    lengths = _lengths(path)
    total = float(lengths.sum())
    stop = min(total, until)
    if stop <= 0:
        return np.zeros((0, 6)), np.zeros(0)
    count = max(1, math.ceil(stop / step - 1e-9))
    distances = np.linspace(0.0, stop, count + 1)[1:]
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    index = np.clip(np.searchsorted(cumulative, distances, side="right") - 1, 0, len(lengths) - 1)
    span = np.where(lengths[index] > 0, lengths[index], 1.0)
    fraction = np.clip((distances - cumulative[index]) / span, 0.0, 1.0)[:, None]
    states = path[index] + fraction * (path[index + 1] - path[index])
    if stop >= total:
        states[-1] = path[-1]
    return states, distances


class _Scene:
    """The checker with the arm following ``motion``: validity of states at given times."""

    def __init__(self, checker: CollisionChecker, motion: HumanMotion) -> None:
        self.checker = checker
        self.motion = motion

    def first_blocked(self, states: np.ndarray, times: np.ndarray) -> int | None:
        """Index of the first of ``states`` (M, 6) in collision with the arm at ``times`` (M,); None if all are clear."""
        if len(states) == 0:
            return None
        poses = self.motion.at(times)
        for i, (q, pose) in enumerate(zip(states, poses)):
            self.checker.set_human(pose)
            if not self.checker.is_valid(q):
                return i
        return None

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
            self.checker.set_human(self.motion.at(t))
            if any(not self.checker.is_motion_valid(a, b) for a, b in zip(rest[:-1], rest[1:])):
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
            self.checker.set_human(pose)
            if not self.checker.is_valid(q):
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


# --- the loop ---------------------------------------------------------------------------------
#: Share of a re-plan's budget kept for the planners' own end-to-end validation of what they return.
VALIDATION_SHARE = 0.2


def _verdict(result, contact: list[bool], initial_s: float, config, reached_s: float | None = None):
    """How an episode ended: at the goal after ``reached_s`` [s], or out of time (``reached_s`` None).

    ``result(status, reason, **fields)`` builds the episode's result; ``contact`` holds one flag per tick.
    """
    if reached_s is not None:
        if any(contact):
            return result(COLLISION, f"reached the goal but touched the arm in {sum(contact)} tick(s)", reached_s=reached_s)
        return result(REACHED, "", reached_s=reached_s)
    if any(contact):
        return result(COLLISION, f"touched the arm in {sum(contact)} tick(s); goal not reached")
    if math.isnan(initial_s):
        return result(TIMEOUT, f"the arm kept the goal or the start blocked for {config.time_limit_s:g} s; nothing was planned")
    return result(TIMEOUT, f"goal not reached within {config.time_limit_s:g} s")


def _initial_plan(scene, planner, start, goal, q, t: float, config, seed):
    """The first plan, made once the worker's arm at ``t`` leaves the start (``q``) and the goal free.

    Returns (the planner's result, its wall time [s]), or (None, nan) while the arm is on the
    goal or the start: there is no path now, so the robot waits for the arm to go before planning.
    """
    checker = scene.checker
    checker.set_human(scene.motion.at(t))
    if not (checker.is_valid(goal) and checker.is_valid(q)):
        return None, math.nan
    began = time.perf_counter()
    first = planner.plan(checker, start, goal, time_limit=config.plan_time_s, seed=seed)
    return first, time.perf_counter() - began


def _replan(scene: _Scene, planner: Planner, q: np.ndarray, path: np.ndarray, goal: np.ndarray, t: float,
            config: SimulationConfig, seed: int) -> tuple[np.ndarray | None, str]:
    """A new path from ``q`` (the robot now) to ``goal`` around the arm at ``t``; (path or None, scope).

    With ``config.rejoin`` a short local plan to the point past the blocked
    stretch comes first (the rest of the old path is kept); the full plan to
    the goal gets what is left of the budget. Every planner call sees the arm
    at ``motion.at(t)``.
    """
    checker = scene.checker
    deadline = time.perf_counter() + config.replan_time_s
    # a planner's time limit excludes the end-to-end validation of the path it
    # returns: a fifth of the budget is kept for that
    deadline_planning = deadline - VALIDATION_SHARE * config.replan_time_s
    if config.rejoin:
        rest = scene.rejoin(path, t, config)
        checker.set_human(scene.motion.at(t))
        if rest is not None and checker.is_valid(rest[0]):
            budget = min(config.rejoin_share * config.replan_time_s, deadline_planning - time.perf_counter())
            if budget > 0:
                local = planner.plan(checker, q, rest[0], time_limit=budget, seed=seed)
                if local.success:
                    # the local path ends bit for bit at rest[0]
                    return np.vstack([np.asarray(local.waypoints, dtype=float), rest[1:]]), "local"
    checker.set_human(scene.motion.at(t))
    left = deadline_planning - time.perf_counter()
    if left <= 0:
        return None, "none"
    fresh = planner.plan(checker, q, goal, time_limit=left, seed=seed)
    return (np.asarray(fresh.waypoints, dtype=float), "full") if fresh.success else (None, "none")


def simulate(checker: CollisionChecker, motion: HumanMotion, start, goal, planner: Planner,
             config: SimulationConfig | None = None, t0: float = 0.0, seed: int = 0) -> EpisodeResult:
    """Run one episode from ``start`` to ``goal`` ((6,) [rad]) with the arm following ``motion`` from ``t0`` [s].

    ``checker`` must have the worker's arm (a workspace with a ``human``
    section); its arm pose is restored afterwards. ``seed`` seeds the
    planner calls (``seed + i`` for the ``i``-th).
    """
    config = config or SimulationConfig()
    if not checker.has_human:
        raise InputError(f"{checker.workspace.name} has no human section; simulating needs the worker's arm")
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    before = checker.human_joints
    try:
        if config.timed:
            from kgp.simulate.timed import run_timed

            return run_timed(_Scene(checker, motion), start, goal, planner, config, float(t0), seed)
        return _run(_Scene(checker, motion), start, goal, planner, config, float(t0), seed)
    finally:
        checker.set_human(before)


def _run(scene: _Scene, start: np.ndarray, goal: np.ndarray, planner: Planner, config: SimulationConfig,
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
    ticks = max(1, math.ceil(config.time_limit_s / dt - 1e-9))
    step = config.speed_rad_s * dt
    for tick in range(1, ticks + 1):
        t = t0 + (tick - 1) * dt
        q = path[0]
        if math.isnan(initial_s):
            first, initial_s = _initial_plan(scene, planner, start, goal, q, t, config, seed)
            if first is not None:
                if not first.success:
                    return result(PLAN_FAILED, f"initial plan {first.status}: {first.reason}")
                path = np.asarray(first.waypoints, dtype=float)
        move = True
        if config.replan and not math.isnan(initial_s):
            blocked = scene.path_blocked(path, t, config)
            if blocked:
                checker.set_human(scene.motion.at(t))
                # with the arm on the goal or on the robot no path exists now: wait instead of asking
                if checker.is_valid(goal) and checker.is_valid(q):
                    began = time.perf_counter()
                    fresh, scope = _replan(scene, planner, q, path, goal, t, config, seed + len(replans) + 1)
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
            return _verdict(result, contact, initial_s, config, reached_s=tick * dt)
    return _verdict(result, contact, initial_s, config)
