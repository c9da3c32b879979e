"""``kg-hybrid``: kg-b's expansion keeping either branch, with RRTConnect for the gap.

The neural phases (the fixed-target expansion, then the other targeting mode from the
two frontiers) use at most ``KGOptions.neural_share`` of the time limit; if the branches
have not met, OMPL's RRTConnect closes the gap between the frontiers with the rest, and
the stitched path is contracted. The only neural planner that calls OMPL.
"""

from __future__ import annotations

import time

import numpy as np

from kgp.collision import CollisionChecker
from kgp.planner.kg import FAILED, SOLVED, TIMEOUT, _bidirectional, _Neural, _Tally, finish
from kgp.planner.shorten import contract
from kgp.planning import ompl
from kgp.planning.result import PlanResult

#: Time [s] OMPL may spend shortening kg-hybrid's RRTConnect repair (at most a quarter of what is left).
REPAIR_SIMPLIFY_S = 0.02


class KGHybrid(_Neural):
    """Neural planning with a repair of the gap: neural first, RRTConnect for that stretch last."""

    name = "kg-hybrid"

    def _plan(self, checker: CollisionChecker, start: np.ndarray, goal: np.ndarray, time_limit: float,
              seed: int | None, started: float, checks: int) -> PlanResult:
        steps = self.options.max_steps
        neural_limit = self.options.neural_share * time_limit  # the rest is RRTConnect's at the least
        tally = _Tally(self._repairs_left())
        forward, backward, connected, reason = _bidirectional(
            self, checker, start, goal, started, neural_limit, self.options.targets, strict=False, max_steps=steps,
            tally=tally,
        )
        middle: list[np.ndarray] = []
        if not connected and time.perf_counter() - started < neural_limit:
            other = "fixed" if self.options.targets == "frontier" else "frontier"
            a, b, connected, reason = _bidirectional(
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
                return finish(self.name, checker, start, goal, None, started, checks, tally.calls, status=TIMEOUT,
                              reason="time limit", repair_rounds=tally.rounds)
            # RRTConnect's raw path zigzags: OMPL's simplification shortens the
            # stretch, with a budget that keeps the query inside its time limit
            raw = ompl.plan_ompl(checker, forward[-1], backward[-1], planner="rrtconnect", time_limit=remaining,
                            simplify=True, simplify_time=min(REPAIR_SIMPLIFY_S, 0.25 * remaining), within_limit=True,
                            validate=False)  # settle() validates the stitched path end to end
            if not raw.success:
                return finish(self.name, checker, start, goal, None, started, checks, tally.calls, status=FAILED,
                              reason=f"repair failed: {raw.reason or raw.status}", repair_rounds=tally.rounds)
            middle = list(raw.waypoints[1:-1])
            repaired_from = len(forward) - 1
        path = np.stack(forward + middle + backward[::-1])
        flags = np.zeros(len(path), dtype=bool)
        if repaired_from is not None:
            flags[repaired_from + 1: repaired_from + 1 + len(middle)] = True
        t0 = time.perf_counter()
        contracted = contract(checker, path, deadline=started + time_limit)
        shortened = time.perf_counter() - t0 + (raw.simplification_time_s if repaired_from is not None else 0.0)
        repaired = _repaired_ranges(path, flags, contracted)
        return finish(self.name, checker, start, goal, contracted, started, checks, tally.calls, repaired=repaired,
                      status=SOLVED, repair_rounds=tally.rounds, simplification_time_s=shortened)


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
