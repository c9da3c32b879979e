"""Seeded planning problems: collision-free start/goal pairs per workspace.

Problem ``i`` of workspace ``w`` depends only on ``(seed, w, i)`` (and the
workspace's roadmap, itself seeded with ``seed``), so a dataset is the same
whatever the number of processes or machines, and a run can be extended (more
workspaces, more problems per workspace) without changing the problems it
already holds.

Both ends of a problem must lie in the largest component of the free joint
space (:class:`kgp.sampling.reachability.Roadmap`): the table-mounted arm has islands
no motion reaches, and a pair across them would cost the oracle its whole time
budget for a certain failure.

With the worker's arm (:mod:`kgp.oracle.human`), problem ``i`` also gets a
time of the motion from its own seed, and its start and goal must be valid,
reachable and (unless trivial pairs are allowed) not joined straight *with
the arm in place at that time*; the roadmap itself is built with the arm
parked, once per workspace.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.human import HumanMotion
from kgp.oracle.human import human_time
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.sampling.task_queries import is_task_query, task_pair

#: Share of each workspace's problems held out for testing (the paper's 90/10).
TEST_FRACTION = 0.1
#: Problems are split in blocks of this size; exactly one per block is a test problem.
SPLIT_BLOCK = 10
TRAIN, TEST = "train", "test"
#: Tags that keep the random streams of problems, splits and generated layouts apart.
_PROBLEM_STREAM, _SPLIT_STREAM = 0, 1
#: Rejection sampling gives up after this many tries (a workspace with no free space).
MAX_TRIES = 100_000


@dataclass(frozen=True, eq=False)
class OracleProblem:
    """One generated oracle query: where it came from (its seed, its split) and what it asks. A query as a
    file, posed in a workspace value, is :class:`kgp.world.problem.Problem`.

    Attributes:
        workspace: workspace name.
        workspace_index: position of the workspace in the run (part of the seed).
        index: problem number within its workspace, from 0.
        seed: the problem's own seed (:func:`problem_seed`); :func:`make_problem` with the same
            ``(seed, workspace_index, index)`` regenerates the problem alone.
        start: start configuration [rad], (6,).
        goal: goal configuration [rad], (6,).
        split: ``"train"`` or ``"test"``.
        human: the worker's arm joints (4, 3) [m] during this problem, or None (no human).
        human_time_s: the motion time of that pose [s]; NaN without a human.
    """

    workspace: str
    workspace_index: int
    index: int
    seed: int
    start: np.ndarray
    goal: np.ndarray
    split: str
    human: np.ndarray | None = None
    human_time_s: float = math.nan


def problem_seed(seed: int, workspace_index: int, index: int) -> int:
    """The per-problem seed (a non-negative int64) derived from the run seed."""
    state = np.random.SeedSequence([seed, workspace_index, index, _PROBLEM_STREAM]).generate_state(1, np.uint64)[0]
    return int(state >> np.uint64(1))


def split_of(seed: int, workspace_index: int, index: int) -> str:
    """``"test"`` for exactly one problem in every block of :data:`SPLIT_BLOCK`, seeded.

    Blocks make the split exactly 10% for any multiple of 10 problems and keep
    it unchanged when a run is extended with more problems.
    """
    block, position = divmod(index, SPLIT_BLOCK)
    rng = np.random.default_rng(np.random.SeedSequence([seed, workspace_index, block, _SPLIT_STREAM]))
    return TEST if position == int(rng.integers(SPLIT_BLOCK)) else TRAIN


def problem_roadmap(checker: CollisionChecker, seed: int) -> Roadmap:
    """The roadmap that decides which configurations problems of run ``seed`` may use.

    Built without the worker's arm (whatever pose ``checker`` sees): the arm moves,
    the roadmap is the static free space.

    Its size (``RoadmapConfig``'s 1,000 nodes) and its seed (the run seed) are part of every
    problem of a dataset: with 600 nodes, the size of the roadmap of the benchmark's fresh
    problems and of :func:`kgp.planner.queries.random_query`, 1 of 40 sampled problems (ws01,
    ws03, seed 0) comes out different, so an existing file would no longer extend with the
    problems it would have had. The two samplers also draw in another order (here a goal is
    drawn only for a valid start), which no change may touch without changing the oracle's
    datasets or the benchmark's fresh problem sets (whose runs.jsonl records no start or goal).
    """
    return Roadmap(checker.with_human(None), RoadmapConfig(seed=seed))


def sample_pair(
    checker: CollisionChecker, rng: np.random.Generator, allow_trivial: bool = False, roadmap: Roadmap | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """A valid start and goal [rad], (6,) each, drawn uniformly within the joint limits.

    With a ``roadmap``, both must be reachable (in its largest component).
    Unless ``allow_trivial``, pairs whose straight joint-space motion is already
    valid are rejected: they teach an imitation learner nothing.
    """
    for _ in range(MAX_TRIES):
        start = checker.robot.sample(rng)
        if not checker.is_valid(start):
            continue
        goal = checker.robot.sample(rng)
        if not checker.is_valid(goal):
            continue
        if roadmap is not None and not (roadmap.reachable(start, checker) and roadmap.reachable(goal, checker)):
            continue
        if allow_trivial or not checker.is_motion_valid(start, goal):
            return start, goal
    raise InputError(f"{checker.workspace.name}: no valid start/goal pair in {MAX_TRIES} tries; the workspace leaves the "
                     "robot too little free space (check its boxes)")


def make_problem(
    checker: CollisionChecker,
    seed: int,
    workspace_index: int,
    index: int,
    allow_trivial: bool = False,
    roadmap: Roadmap | None = None,
    motion: HumanMotion | None = None,
    queries: str = "uniform",
) -> OracleProblem:
    """Problem ``index`` of the workspace at ``workspace_index`` (the checker's) for run ``seed``.

    The oracle passes ``problem_roadmap(checker, seed)``; without a roadmap the
    pair may straddle unreachable islands. With a ``motion`` (the checker's
    workspace must have a human arm) the pair is drawn against the arm at the
    problem's time (``checker`` itself is not changed). ``queries`` (``uniform``, ``task``, ``mixed``;
    :mod:`kgp.sampling.task_queries`) says whether the pair is uniform or task-like (the workspace's task regions).
    """
    own_seed = problem_seed(seed, workspace_index, index)
    pose, time_s = None, math.nan
    if motion is not None:
        time_s = human_time(own_seed, motion)
        pose = motion.at(time_s)
        checker = checker.with_human(pose)
    draw = task_pair if is_task_query(queries, index) else sample_pair
    start, goal = draw(checker, np.random.default_rng(own_seed), allow_trivial, roadmap)
    return OracleProblem(
        workspace=checker.workspace.name,
        workspace_index=workspace_index,
        index=index,
        seed=own_seed,
        start=start,
        goal=goal,
        split=split_of(seed, workspace_index, index),
        human=pose,
        human_time_s=time_s,
    )
