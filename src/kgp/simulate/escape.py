"""Leaving before the bound traps the robot (the bounded prediction, :mod:`kgp.simulate.prediction`).

Under the bounded prediction a robot at rest can start only where every capsule of the sensed arm is
farther than its reach over a step, its stop and a tick at rest: ``v_h (L + 3 dt) + e_h`` (about 0.2 m
at 2 m/s, no latency; docs/simulate.md, "The reachable set"). Once the arm is that close to a robot at
rest, no motion passes the braking rule, and if the arm comes on it touches the robot: the way out has
to be taken *before* the robot stops there.

:func:`leave_before_trap` asks, every tick, whether the robot's stop (braking to rest from where it is;
on an escape, its motion ahead) would have the arm's heading within that distance plus
:data:`TRAP_MARGIN_M` over :data:`TRAP_HORIZON_S`, the heading closing in on it by :data:`CLOSING_M` (a
robot that nears a still arm is stopped by the braking rule, and the arm does not come at it); if so it
takes a straight move to one of the seeded configurations around the stop
(:func:`kgp.simulate.waysout.candidates`) that stays beyond the restart distance over the look-ahead
(the shortest of those that end twice the margin beyond it; else the one that ends farthest), clear of
the heading all along; recorded as a re-plan of scope ``escape``. The braking rule still decides every
tick: an escape it forbids is not taken (:class:`WayOutLedger` then records it as failed).
"""

from __future__ import annotations

import math
import time

import numpy as np

from kgp.simulate.motion import brake

#: Separation [m] beyond the restart distance below which the robot leaves instead of coming to rest.
TRAP_MARGIN_M = 0.05
#: How far ahead [s] of the stop the heading is asked whether the arm comes within the margin.
TRAP_HORIZON_S = 0.3
#: How much [m] the arm's heading must close in on the stop over the horizon for the robot to leave.
CLOSING_M = 0.02
#: Samples per second of the escape's ranking (coarse: the chosen move is checked at the full rate).
RANKING_RATE_HZ = 30.0
#: How many of the best-ranked escapes are timed and checked (timing one takes a few milliseconds).
ESCAPES_TRIED = 2


def _slack_held(run, q: np.ndarray, times: np.ndarray) -> float:
    """Least restart slack [m] of the robot held at ``q`` at ``times`` against the heading."""
    return float(run.scene.restart_slack(np.repeat(q[None], len(times), axis=0), times).min())


def _trapped(run, t: float) -> tuple[bool, object]:
    """(whether the robot's stop, or an escape's motion ahead, comes within the margin of the restart
    distance over the horizon; the braking to rest from where it is)."""
    timed = run.timed
    stop = brake(run.motion, run.k, timed.limits, timed.rate)
    if run.escaping is run.motion:
        ahead = np.arange(1, math.ceil(TRAP_HORIZON_S * timed.rate) + 1)
        index = np.minimum(run.k + ahead, len(run.motion) - 1)[::max(1, timed.per_tick)]
        slack = run.scene.restart_slack(run.motion.positions[index], t + ahead[::max(1, timed.per_tick)] / timed.rate)
        return bool(slack.min() < TRAP_MARGIN_M), stop
    t_rest = t + (len(stop) - 1) / timed.rate
    times = t_rest + np.linspace(0.0, TRAP_HORIZON_S, 10)
    slack = run.scene.restart_slack(np.repeat(stop.positions[-1][None], len(times), axis=0), times)
    # the arm closing in on the stop (a robot that itself nears a still arm is stopped by the braking rule, and
    # the arm does not come at it)
    return bool(slack.min() < TRAP_MARGIN_M and slack[-1] < slack[0] - CLOSING_M), stop


def leave_before_trap(run, t: float) -> bool:
    """Take an escape if the robot would otherwise come to rest where the bound traps it; whether one was
    taken. Only for a prediction with a restart distance (``restart_slack``: the bounded one)."""
    if not hasattr(run.scene, "restart_slack") or run.separation is None:
        return False
    trapped, stop = _trapped(run, t)
    if not trapped:
        return False
    q_now = run.motion.positions[run.k]
    if not np.any(run.motion.velocities[run.k]) and _slack_held(run, q_now, np.array([t])) <= 0:
        return False  # at rest within the restart distance: no motion can pass the braking rule
    chosen = _best_escape(run, stop, t)
    if chosen is None:
        return False
    run.motion, run.k, run.hold_at = chosen, 0, len(chosen) - 1
    run.escaping = chosen
    run.plan_id += 1
    run.retreats.append(t)
    return True


def _best_escape(run, stop, t: float):
    """The escape motion (braking, then a straight move), or None; one re-plan of scope ``escape``."""
    from kgp.simulate.result import Replan
    from kgp.simulate.waysout import candidates, straight_positions

    began = time.perf_counter()
    config, timed = run.config, run.timed
    q = stop.positions[-1]
    t_rest = t + (len(stop) - 1) / timed.rate
    targets = candidates(run, q)
    chosen = None
    if len(targets):
        limits = timed.limits
        scale = min(1.0, run.scene.speed_scale(q, limits, config.dt))
        after = np.arange(1, max(2, math.ceil(config.lookahead_s * RANKING_RATE_HZ)) + 1) / RANKING_RATE_HZ
        states = straight_positions(q, targets, limits.velocity_array * scale, limits.acceleration_array, after)
        slack = run.scene.restart_slack(states.reshape(-1, len(q)), np.tile(t_rest + after, len(targets)))
        slack = slack.reshape(len(targets), len(after))
        # the robot must stay restartable all along (min), and how far beyond it it ends up counts; of those
        # that end up twice the margin beyond it the shortest move is tried first (the least detour), then the rest
        score = np.where(slack.min(axis=1) > 0, slack[:, len(after) // 2:].min(axis=1), -np.inf)
        held = _slack_held(run, q, t_rest + after)
        static = run.truth.checker.with_human(None)
        enough = score >= 2 * TRAP_MARGIN_M
        detour = np.abs(targets - q).max(axis=1)
        order = np.lexsort((np.where(enough, detour, -score), ~enough))
        for i in order[:ESCAPES_TRIED]:
            if score[i] <= max(held, TRAP_MARGIN_M) or time.perf_counter() >= began + config.replan_time_s:
                break
            if not static.is_motion_valid(q, targets[i]):
                continue
            motion = stop.then(run._timed(np.stack([q, targets[i]])))
            if timed.first_contact(motion, 0, t, hold_at=len(motion) - 1) == math.inf:
                chosen = motion
                break
    run.replans.append(Replan(time_s=t, latency_s=time.perf_counter() - began, success=chosen is not None,
                              scope="escape"))
    if chosen is not None:
        run.ledger.taken(len(run.replans) - 1, chosen, len(stop) - 1, t)
    return chosen


class WayOutLedger:
    """Ways out and escapes counted as taken only when the robot leaves its stop along them.

    A planned way out or an escape starts with the braking to rest; the braking rule then decides, tick by
    tick, whether the robot may move on along it. :meth:`taken` notes one (its re-plan's index, its motion,
    the sample where the braking ends); :meth:`settle` after each tick marks its re-plan failed if the
    motion was replaced, or the episode ended, before the robot passed that sample.
    """

    def __init__(self) -> None:
        self.pending: list[tuple[int | None, object, int, float]] = []

    def taken(self, index: int | None, motion, rest_at: int, t: float) -> None:
        """Note a way out (its re-plan's index, None for the fallback moves; its motion; the sample where its
        braking ends; the tick time recorded in ``retreats``)."""
        self.pending.append((index, motion, rest_at, t))

    def settle(self, run, final: bool = False) -> None:
        """After a tick (``final``: the episode's last): drop the ways out not taken from ``run.retreats`` and
        mark their re-plans failed."""
        from dataclasses import replace

        keep = []
        for index, motion, rest_at, t in self.pending:
            if run.motion is motion and run.k > rest_at:
                continue  # left the stop along it: taken
            if run.motion is motion and not final:
                keep.append((index, motion, rest_at, t))
                continue
            if index is not None:
                run.replans[index] = replace(run.replans[index], success=False)
            if t in run.retreats:
                run.retreats.remove(t)
        self.pending = keep
