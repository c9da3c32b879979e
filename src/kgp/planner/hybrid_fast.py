"""``kg-hybrid-fast``: kg-hybrid's plan with kg-b-fast's compiled search for the neural phase.

The branches grow in :mod:`kgp.planner.kg_kernel` (kg-b-fast's one kernel call per slice), keeping either
branch's feasible prediction as kg-hybrid does, for at most ``neural_share`` of the time limit; if they have
not met, rrtconnect-fast closes the gap between the two frontiers with the rest of the time, and the stitched
path is shortened by the same compiled shortening as kg-b-fast's. Where kg-hybrid runs a second neural phase
(the other targeting mode from the frontiers) before its gap, this one goes to the gap at once. On a checker
without kernels (pybullet) it is kg-hybrid.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.query import Claim, Query
from kgp.contract.result import PlanResult, PlanStatus
from kgp.planner import rrtconnect
from kgp.planner.hybrid import KGHybrid
from kgp.planner.kg import FAILED, TIMEOUT
from kgp.planner.kg_fast import KGPlannerBFast


class KGHybridFast(KGPlannerBFast):
    """kg-hybrid with the compiled neural phase and rrtconnect-fast for the gap."""

    name = "kg-hybrid-fast"
    defaults = {**KGHybrid.defaults, "keep_branch": True}

    def plan(self, checker: CollisionChecker, start, goal, time_limit: float = 1.0, seed: int | None = None) -> PlanResult:
        if checker.kernel_scene() is None:  # no compiled layer: kg-hybrid itself (the same options), under this name
            result = KGHybrid(self.model, self.options).plan(checker, start, goal, time_limit, seed)
            return replace(result, planner=self.name)
        return super().plan(checker, start, goal, time_limit, seed)

    def _neural_limit(self, query: Query) -> float:
        return self.options.neural_share * query.time_limit

    def _unconnected(self, query: Query, forward: np.ndarray, backward: np.ndarray, state: np.ndarray, geometry: tuple,
                     scene: tuple, status: PlanStatus) -> Claim:
        """rrtconnect-fast between the frontiers in the time left, the stitched path shortened."""
        calls, rounds = int(state[3]), int(state[4])
        remaining = query.time_limit - query.elapsed()
        if remaining <= 0:
            return Claim(TIMEOUT, network_calls=calls, repair_rounds=rounds)
        ahead, behind = forward[: state[1]], backward[: state[2]]
        found = rrtconnect.search(query.checker, ahead[-1], behind[-1], remaining, seed=query.seed or 0)
        if found.waypoints is None:
            timeout = found.status == TIMEOUT
            return Claim(TIMEOUT if timeout else FAILED, network_calls=calls, repair_rounds=rounds,
                         reason="time limit (in the gap's RRTConnect)" if timeout else f"repair failed: {found.reason}")
        path = np.concatenate([ahead, found.waypoints[1:-1], behind[::-1]])
        t0 = time.perf_counter()
        short = self._shortened(query.checker, path, max(rounds, 1), query.seed, query.deadline, geometry, scene)
        return Claim(waypoints=short, network_calls=calls, repair_rounds=rounds,
                     simplification_time_s=time.perf_counter() - t0)
