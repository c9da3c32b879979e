"""OMPL's planners (from the oracle's registry) behind the common planner interface."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from kgp.collision import CollisionChecker
from kgp.oracle.planners import PLANNERS, plan_ompl
from kgp.planner.base import PlanResult, register


@dataclass
class OmplPlanner:
    """An OMPL geometric planner; ``simplify`` runs OMPL's path simplification after it,
    within what the solve left of the time limit.

    Non-anytime planners (RRT, RRTConnect) return at their first solution;
    anytime ones (RRT*, BIT*, Informed RRT*) use the whole time limit unless
    ``stop`` (polled during the solve) ends them early; BFMT* plans with a
    fixed number of samples set through ``configure``.
    """

    name: str
    ompl_name: str
    simplify: bool = False

    def plan(self, checker: CollisionChecker, start, goal, time_limit: float = 1.0, seed: int | None = None,
             stop: Callable[[], bool] | None = None, configure: Callable[[object], None] | None = None) -> PlanResult:
        raw = plan_ompl(checker, np.asarray(start, float), np.asarray(goal, float), planner=self.ompl_name,
                        time_limit=time_limit, simplify=self.simplify, stop=stop, configure=configure,
                        within_limit=True)
        solved = raw.success
        return PlanResult(
            planner=self.name,
            status=raw.status,
            waypoints=raw.waypoints if solved else np.zeros((0, 6)),
            planning_time_s=raw.planning_time_s,
            ee_path_length_m=raw.cost_ee_m,
            joint_path_length_rad=raw.cost_joint_rad,
            collision_checks=raw.checks,
            reason=raw.reason,
        )


def _factory(ompl_name: str):
    def make(simplify: bool = False, **_ignored) -> OmplPlanner:
        return OmplPlanner(name=ompl_name, ompl_name=ompl_name, simplify=simplify)

    return make


for _name in PLANNERS:
    register(_name, neural=False, help=f"OMPL {_name}")(_factory(_name))
