"""OMPL's planners, as the oracle first had them: this module re-exports :mod:`kgp.planning.ompl`.

New code imports :mod:`kgp.planning.ompl` (the solver) and :mod:`kgp.planning.result`
(the result type) directly.
"""

from __future__ import annotations

from kgp.planning.ompl import PLANNERS, STATUSES, PlannerSpec, get_planner, import_ompl, plan_ompl
from kgp.planning.result import PlanResult, PlanStatus, validate_path

SOLVED, APPROXIMATE, FAILED, INVALID = PlanStatus.SOLVED, PlanStatus.APPROXIMATE, PlanStatus.FAILED, PlanStatus.INVALID
_ompl = import_ompl  # the name bench/runner.py and tests imported

__all__ = ["APPROXIMATE", "FAILED", "INVALID", "PLANNERS", "PlanResult", "PlannerSpec", "SOLVED", "STATUSES",
           "get_planner", "plan_ompl", "validate_path"]
