"""Task-like queries: from the stow configuration (perturbed) to a tool pose in a scene's task region.

A goal is the inverse kinematics (:func:`kgp.robot.ik.ik`) of a tool0 pose drawn from one of the
workspace's task regions (:class:`kgp.world.regions.TaskRegion`: a point of its box, the tool axis
within its tilt of its approach direction, any turn about that axis); one of the IK solutions
that is collision-free and in the reachable free space is taken at random. A start is
:data:`kgp.world.regions.STOW` plus a seeded perturbation (each joint normal, its spread drawn per
query in [0, 0.2] rad), or, for a quarter of the queries, another task goal (region to region).

Query modes (``kgp oracle --queries``, ``kgp bench --queries``): ``uniform`` (both ends uniform
in the joint limits, the behaviour before task regions), ``task`` (every query task-like) and
``mixed`` (odd problem indices task-like, even ones uniform).
"""

from __future__ import annotations

import numpy as np

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.robot.ik import ik
from kgp.sampling.reachability import Roadmap
from kgp.world.regions import STOW

QUERY_MODES = ("uniform", "task", "mixed")
#: Largest per-joint spread [rad] of the stow start's perturbation.
STOW_SPREAD = 0.2
#: Share of task-like queries that start at another task goal instead of the stow pose.
REGION_TO_REGION = 0.25
#: Tool poses (or perturbations) tried before a workspace is called unfit for task-like queries.
MAX_TRIES = 2000


def check_queries(mode: str, workspaces=()) -> str:
    """``mode`` if it is a query mode; with ``task`` or ``mixed`` every workspace must publish task regions."""
    if mode not in QUERY_MODES:
        raise InputError(f"unknown query mode {mode!r}; allowed: {', '.join(QUERY_MODES)}")
    if mode != "uniform":
        bare = [workspace.name for workspace in workspaces if not workspace.tasks]
        if bare:
            raise InputError(f"--queries {mode} needs task regions; workspace {bare[0]!r} has none (a template's scene "
                             "families have them, docs/workspaces.md): use --queries uniform")
    return mode


def is_task_query(mode: str, index: int) -> bool:
    """Whether problem ``index`` of a run in ``mode`` is task-like."""
    return mode == "task" or (mode == "mixed" and index % 2 == 1)


def _reachable(q: np.ndarray, checker: CollisionChecker, roadmap: Roadmap | None) -> bool:
    return checker.is_valid(q) and (roadmap is None or roadmap.reachable(q, checker))


def stow_start(checker: CollisionChecker, rng: np.random.Generator, roadmap: Roadmap | None = None) -> np.ndarray:
    """The stow configuration plus a seeded perturbation [rad], (6,): valid and reachable."""
    robot = checker.robot
    spread = rng.uniform(0.0, STOW_SPREAD)
    for _ in range(MAX_TRIES):
        q = np.clip(np.asarray(STOW) + rng.normal(0.0, spread, robot.dof), robot.lower_array, robot.upper_array)
        if _reachable(q, checker, roadmap):
            return q
        spread = min(STOW_SPREAD, spread + 0.01)  # the stow pose itself blocked: look further out
    raise InputError(f"{checker.workspace.name}: the stow configuration and {MAX_TRIES} perturbations of it are in "
                     "collision; the workspace leaves the arm no room to stow")


def task_goal(checker: CollisionChecker, rng: np.random.Generator, roadmap: Roadmap | None = None) -> np.ndarray:
    """A configuration [rad], (6,), that puts tool0 at a pose sampled from one of the workspace's task regions."""
    workspace, robot = checker.workspace, checker.robot
    if not workspace.tasks:
        raise InputError(f"{workspace.name}: no task regions; task-like queries need a template's scene (docs/workspaces.md)")
    for _ in range(MAX_TRIES):
        region = workspace.tasks[int(rng.integers(len(workspace.tasks)))]
        solutions = ik(region.sample_pose(rng, workspace.base), robot)
        for row in rng.permutation(len(solutions)):
            if _reachable(solutions[row], checker, roadmap):
                return solutions[row]
    raise InputError(f"{workspace.name}: no collision-free, reachable IK solution for {MAX_TRIES} tool poses in its "
                     "task regions; check the regions against the obstacles")


def task_pair(checker: CollisionChecker, rng: np.random.Generator, allow_trivial: bool = False,
              roadmap: Roadmap | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A task-like start and goal [rad], (6,) each; unless ``allow_trivial``, not joined by a valid straight motion."""
    for _ in range(MAX_TRIES):
        start = task_goal(checker, rng, roadmap) if rng.random() < REGION_TO_REGION else stow_start(checker, rng, roadmap)
        goal = task_goal(checker, rng, roadmap)
        if allow_trivial or not checker.is_motion_valid(start, goal):
            return start, goal
    raise InputError(f"{checker.workspace.name}: every task-like query of {MAX_TRIES} draws is a straight motion; "
                     "pass --allow-trivial")
