"""The planning contract every planner, the oracle, the benchmark and simulation share.

- :mod:`kgp.contract.result`: :class:`PlanStatus`, :class:`PlanResult`, the
  :class:`Planner` protocol and :func:`settle`, the one function that turns a
  planner's claim into a result (it re-validates a claimed path and measures it).
- :mod:`kgp.contract.ompl`: OMPL's planners in the checker's joint space
  (:func:`plan_ompl`), below both the oracle and the planner package.

Nothing here imports :mod:`kgp.oracle`, :mod:`kgp.planner` or :mod:`kgp.bench`.
"""

from kgp.contract.result import Planner, PlanResult, PlanStatus, settle, validate_path

__all__ = ["PlanResult", "PlanStatus", "Planner", "settle", "validate_path"]
