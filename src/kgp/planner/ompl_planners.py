"""OMPL's planners behind the common planner interface (the registry names them: ``rrt``, ``rrtstar`` ...)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract import ompl
from kgp.contract.result import PlanResult
from kgp.errors import InputError


@dataclass(frozen=True)
class OmplOptions:
    """The options an OMPL planner takes from :func:`kgp.planner.registry.make_planner`.

    Attributes:
        simplify: run OMPL's path simplification after the solve, within what it left of the time limit.
            Off by default, as for every planner family (the raw path); ``rrtconnect-simplify`` is the
            pipeline that simplifies.
    """

    simplify: bool = False


#: The keywords of :class:`OmplOptions`.
OPTIONS = tuple(f.name for f in dataclasses.fields(OmplOptions))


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
        """Plan within ``time_limit`` [s], simplification included; the result is settled by
        :func:`kgp.contract.result.settle` inside :func:`kgp.contract.ompl.plan_ompl`."""
        result = ompl.plan_ompl(checker, np.asarray(start, float), np.asarray(goal, float), planner=self.ompl_name,
                                time_limit=time_limit, simplify=self.simplify, stop=stop, configure=configure,
                                within_limit=True)
        return result if self.name == self.ompl_name else dataclasses.replace(result, planner=self.name)


def make_ompl_planner(name: str, simplify: bool = False, **unknown) -> OmplPlanner:
    """The OMPL planner ``name`` (a key of :data:`kgp.contract.ompl.PLANNERS`).

    Raises:
        InputError: ``name`` is not an OMPL planner, or an option is not one of :data:`OPTIONS`
            (a typo must not silently do nothing).
    """
    spec = ompl.get_planner(name)
    if unknown:
        raise InputError(f"planner {name!r} does not take {', '.join(sorted(unknown))}; allowed: {', '.join(OPTIONS)}")
    return OmplPlanner(name=spec.name, ompl_name=spec.name, simplify=bool(simplify))


def make_moveit_pipeline(name: str, ompl_name: str, simplify: bool = True, **unknown) -> OmplPlanner:
    """MoveIt's default pipeline as the planner ``name``: OMPL's ``ompl_name``, then OMPL's path simplification
    (``SimpleSetup::simplifySolution``) in what the solve left of the time limit, as MoveIt's planning context
    runs it (``simplify_solutions``, on by default); its planning time includes the simplification.

    Raises:
        InputError: ``simplify=False`` (the simplification is what this planner is; the raw path is
            ``ompl_name``'s) or another option.
    """
    if unknown:
        raise InputError(f"planner {name!r} does not take {', '.join(sorted(unknown))}; allowed: {', '.join(OPTIONS)}")
    if not simplify:
        raise InputError(f"planner {name!r} always simplifies its path; plan with {ompl_name!r} for the raw path")
    return OmplPlanner(name=name, ompl_name=ompl.get_planner(ompl_name).name, simplify=True)
