"""What an episode did: :class:`EpisodeResult`, its re-plans (:class:`Replan`) and statuses."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Episode statuses; only ``reached`` is a success.
REACHED, COLLISION, TIMEOUT, PLAN_FAILED = "reached", "collision", "timeout", "plan-failed"
STATUSES = (REACHED, COLLISION, TIMEOUT, PLAN_FAILED)


@dataclass(frozen=True)
class Replan:
    """One planner call made during execution.

    Attributes:
        time_s: simulated time of the call [s] (motion time, like ``t0``).
        latency_s: wall-clock duration of the re-plan [s]: finding where to rejoin the
            path, every planner call it made and their own validation.
        success: whether it returned a path (a returned path is always taken).
        scope: ``local`` (a path to a point past the blocked stretch, the rest kept),
            ``full`` (a path to the goal), ``none`` (failed), ``way-out`` (timed: a planned
            way out for a robot the arm will reach where it stops) or ``escape`` (the bounded
            prediction: a move away before the robot would come to rest within the restart distance,
            :mod:`kgp.simulate.escape`); for these two ``success`` is whether one was found and the
            robot then left its stop along it (the braking rule may forbid it).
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
        retreats: simulated times [s] at which the robot took a way out (timed only): planned, back
            along its path or along one joint.
        min_separation_m: the smallest distance [m] between the robot and the true arm over every
            executed sample (timed, fast checker; NaN otherwise); negative: the depth of a contact.
        cornered: simulated times [s] at which no way out was clear of the predicted arm (timed): the
            robot took the one that meets it latest.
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
    min_separation_m: float = math.nan
    cornered: tuple[float, ...] = ()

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


def verdict(result, contact: list[bool], initial_s: float, config, reached_s: float | None = None):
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
        return result(TIMEOUT, f"the arm kept the goal or the start blocked for {config.episode_time_s:g} s; nothing was planned")
    return result(TIMEOUT, f"goal not reached within {config.episode_time_s:g} s")
