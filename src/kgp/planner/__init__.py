"""Online planning: KG-Planner A and B (the paper), named improvements, and the
OMPL planners, all behind one interface (:class:`~kgp.contract.result.Planner`),
one result type (:class:`~kgp.contract.result.PlanResult`) and one registry
(:mod:`kgp.planner.registry`, which loads torch: imported on first use; :mod:`kgp.planner.catalog`
names every planner without importing one)."""

from kgp.contract.result import Planner, PlanResult, PlanStatus

__all__ = ["PlanResult", "PlanStatus", "Planner", "make_planner", "needs_model", "planner_names"]


def __getattr__(name: str):
    if name in ("make_planner", "needs_model", "planner_names"):
        from kgp.planner import registry

        return getattr(registry, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
