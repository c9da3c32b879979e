"""``kg-hybrid``: kg-b's expansion keeping either branch, with RRTConnect for the gap.

The neural phases (the fixed-target expansion, then the other targeting mode from the
two frontiers) use at most ``KGOptions.neural_share`` of the time limit; if the branches
have not met, OMPL's RRTConnect closes the gap between the frontiers with the rest, and
the stitched path is contracted. The only neural planner that calls OMPL; with ``gap="fast"``
(:attr:`kgp.planner.kg.KGOptions.gap`) rrtconnect-fast closes the gap instead, where the checker has kernels.
"""

from __future__ import annotations

import time

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract import ompl
from kgp.contract.query import Claim, Query
from kgp.contract.result import PlanStatus
from kgp.planner import rrtconnect
from kgp.planner.kg import FAILED, SOLVED, TIMEOUT, NeuralPlanner, Tally, bidirectional
from kgp.planner.shorten import contract

#: Time [s] OMPL may spend shortening kg-hybrid's RRTConnect repair (at most a quarter of what is left).
REPAIR_SIMPLIFY_S = 0.02


class KGHybrid(NeuralPlanner):
    """Neural planning with a repair of the gap: neural first, RRTConnect for that stretch last."""

    name = "kg-hybrid"
    # a stuck gap goes to RRTConnect early: a long neural slide along a box costs more (docs/results.md)
    defaults = {"max_steps": 50, "repair_budget": 10}

    def _plan(self, query: Query) -> Claim:
        checker, start, goal, started, time_limit = query.checker, query.start, query.goal, query.started, query.time_limit
        steps = self.options.max_steps
        neural_limit = self.options.neural_share * time_limit  # the rest is RRTConnect's at the least
        tally = Tally(self._repairs_left())
        forward, backward, connected, reason = bidirectional(
            self, checker, start, goal, started, neural_limit, self.options.targets, strict=False, max_steps=steps,
            tally=tally,
        )
        middle: list[np.ndarray] = []
        if not connected and time.perf_counter() - started < neural_limit:
            other = "fixed" if self.options.targets == "frontier" else "frontier"
            a, b, connected, reason = bidirectional(
                self, checker, forward[-1], backward[-1], started, neural_limit, other, strict=False, max_steps=steps,
                tally=tally,
            )
            if connected:
                middle = a[1:] + b[::-1][:-1]
            else:
                forward, backward = forward + a[1:], backward + b[1:]
        repaired_from = None
        if not connected:
            remaining = time_limit - (time.perf_counter() - started)
            if remaining <= 0:
                return Claim(TIMEOUT, network_calls=tally.calls, repair_rounds=tally.rounds)
            gap, failure, gap_shortened = self._gap(checker, forward[-1], backward[-1], remaining, query.seed)
            if gap is None:  # the gap's RRTConnect had the query's remaining time: its timeout is the query's
                timeout = failure == TIMEOUT
                return Claim(TIMEOUT if timeout else FAILED, network_calls=tally.calls, repair_rounds=tally.rounds,
                             reason="time limit (in the gap's RRTConnect)" if timeout else f"repair failed: {failure}")
            middle = list(gap[1:-1])
            repaired_from = len(forward) - 1
        path = np.stack(forward + middle + backward[::-1])
        flags = np.zeros(len(path), dtype=bool)
        if repaired_from is not None:
            flags[repaired_from + 1: repaired_from + 1 + len(middle)] = True
        t0 = time.perf_counter()
        contracted = contract(checker, path, deadline=query.deadline)
        shortened = time.perf_counter() - t0 + (gap_shortened if repaired_from is not None else 0.0)
        repaired = _repaired_ranges(path, flags, contracted)
        return Claim(SOLVED, contracted, network_calls=tally.calls, repaired=tuple(repaired), repair_rounds=tally.rounds,
                     simplification_time_s=shortened)

    def _gap(self, checker: CollisionChecker, a: np.ndarray, b: np.ndarray, remaining: float,
             seed: int | None) -> tuple[np.ndarray | None, str, float]:
        """RRTConnect from frontier ``a`` to frontier ``b`` in ``remaining`` [s], shortened (RRTConnect's raw path
        zigzags) within a budget that keeps the query inside its limit: (the path or None, why not (``timeout``
        when the time ran out), the shortening's time [s]). Not validated here: settle() validates the stitched
        path end to end."""
        budget = min(REPAIR_SIMPLIFY_S, 0.25 * remaining)
        if self.options.gap == "fast" and checker.kernel_scene() is not None:
            began = time.perf_counter()
            found = rrtconnect.search(checker, a, b, remaining, seed=seed or 0)
            if found.waypoints is None:
                return None, TIMEOUT if found.status == TIMEOUT else found.reason, 0.0
            t0 = time.perf_counter()
            gap = rrtconnect.shorten(checker, found.waypoints, seed or 0, min(began + remaining, t0 + budget))
            return gap, "", time.perf_counter() - t0
        raw = ompl.plan_ompl(checker, a, b, planner="rrtconnect", time_limit=remaining, simplify=True,
                             simplify_time=budget, within_limit=True, validate=False)
        if raw.success:
            return raw.waypoints, "", raw.simplification_time_s
        # RRTConnect ends with an approximate path only when its time ran out: the query's time limit, as for
        # every family (docs/formats.md, "Planning statuses"); it was reported as "repair failed"
        ran_out = raw.status in (TIMEOUT, PlanStatus.APPROXIMATE)
        return None, TIMEOUT if ran_out else raw.reason or str(raw.status), 0.0


def _repaired_ranges(path: np.ndarray, flags: np.ndarray, contracted: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges in ``contracted`` of segments touching a repaired waypoint of ``path``."""
    if not flags.any():
        return []
    # contracted is a sub-sequence of path: map each kept waypoint to its index in path
    index, kept = 0, []
    for q in contracted:
        while not np.array_equal(path[index], q):
            index += 1
        kept.append(index)
    marked = [i for i, k in enumerate(kept) if flags[k]]
    if not marked:
        return []
    return [(max(0, marked[0] - 1), min(len(kept) - 1, marked[-1] + 1))]
