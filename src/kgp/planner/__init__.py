"""Online planning: KG-Planner A and B (the paper), named improvements, and the
OMPL planners, all behind one interface (:class:`~kgp.planner.base.Planner`)
and one result type (:class:`~kgp.planner.base.PlanResult`)."""

from kgp.planner.base import PlanResult, Planner, make_planner, planner_names

__all__ = ["PlanResult", "Planner", "make_planner", "planner_names"]
