"""Older import names of the planning contract, kept working.

The contract lives in :mod:`kgp.planning.result` (:class:`PlanStatus`, :class:`PlanResult`,
:class:`Planner`, :func:`settle`) and the registry in :mod:`kgp.planner.registry`; new code
imports those. Nothing in a planner imports this module or the registry.
"""

from __future__ import annotations

from kgp.planning.result import PlanResult, PlanStatus, Planner

SOLVED, FAILED, TIMEOUT, INVALID, APPROXIMATE = (PlanStatus.SOLVED, PlanStatus.FAILED, PlanStatus.TIMEOUT,
                                                 PlanStatus.INVALID, PlanStatus.APPROXIMATE)

__all__ = ["APPROXIMATE", "FAILED", "INVALID", "PlanResult", "PlanStatus", "Planner", "SOLVED", "TIMEOUT", "finish",
           "is_neural", "make_planner", "planner_names", "register"]


def make_planner(name: str, model=None, **options) -> Planner:
    """:func:`kgp.planner.registry.make_planner`."""
    from kgp.planner import registry  # noqa: PLC0415 - the registry sits above this module

    return registry.make_planner(name, model, **options)


def planner_names(neural: bool | None = None) -> list[str]:
    """:func:`kgp.planner.registry.planner_names`."""
    from kgp.planner import registry  # noqa: PLC0415

    return registry.planner_names(neural)


def is_neural(name: str) -> bool:
    """:func:`kgp.planner.registry.is_neural`."""
    from kgp.planner import registry  # noqa: PLC0415

    return registry.is_neural(name)


def register(name: str, neural: bool, help: str = ""):
    """Decorator form of :func:`kgp.planner.registry.register`."""
    from kgp.planner import registry  # noqa: PLC0415

    def wrap(factory):
        registry.register(name, factory, neural, help)
        return factory

    return wrap


def __getattr__(name: str):
    if name == "finish":  # the neural planners' helper; imported on demand (it loads torch)
        from kgp.planner.kg import finish  # noqa: PLC0415

        return finish
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
