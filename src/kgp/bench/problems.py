"""The benchmark's problems: an oracle dataset's test split, fresh seeded queries, or a folder of problem files.

A :class:`BenchProblem` carries what every planner row sees (workspace,
start, goal) and the fallback reference cost for the margin rule (the
oracle's stored EE cost, NaN for fresh problems). Problems are interleaved
across workspaces (problem 0 of every workspace, then problem 1, ...), so
``--limit`` keeps every workspace in a short run.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kgp.collision import CollisionChecker
from kgp.contract.result import query_problem
from kgp.errors import FormatError, InputError
from kgp.files.reading import MAX_URDF_BYTES, read_bounded
from kgp.oracle.dataset import read_dataset
from kgp.planner.queries import random_query
from kgp.robot import get_robot
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.sampling.task_queries import check_queries, is_task_query, task_pair
from kgp.world.workspace import Workspace

#: Tag that keeps the fresh problems' random stream apart from others seeded alike.
_FRESH_STREAM = 7
#: Roadmap nodes for the reachability test of fresh problems.
ROADMAP_NODES = 600


@dataclass(frozen=True, eq=False)
class BenchProblem:
    """One query of the benchmark.

    Attributes:
        workspace: workspace name.
        index: problem number within its workspace (the dataset's index for dataset problems).
        start, goal: [rad], (6,).
        oracle_cost_m: the oracle's EE path cost [m] on it (NaN if unknown or unsolved).
    """

    workspace: str
    index: int
    start: np.ndarray
    goal: np.ndarray
    oracle_cost_m: float = math.nan

    @property
    def key(self) -> tuple[str, int]:
        return (self.workspace, self.index)


@dataclass(frozen=True)
class ProblemSet:
    """Problems and the workspaces they live in.

    Attributes:
        source: ``dataset:<path>``, ``fresh`` or ``fresh+trivial``.
        resolution_rad: the motion-check resolution the problems were made with [rad].
        refused: one line per problem file with an end in collision or outside the joint limits,
            naming the file (its runs are ``refused``, counted apart); empty for other sources.
    """

    source: str
    workspaces: dict[str, Workspace]
    problems: tuple[BenchProblem, ...]
    resolution_rad: float = 0.01
    refused: tuple[str, ...] = ()


#: Most fresh problems per workspace of one benchmark (docs/formats.md, "Limits"); the paper uses 400.
MAX_FRESH_PER = 10_000


def interleave(problems: list[BenchProblem], order: list[str]) -> list[BenchProblem]:
    """Round-robin over workspaces in ``order``, each in index order."""
    by = {name: sorted((p for p in problems if p.workspace == name), key=lambda p: p.index) for name in order}
    out: list[BenchProblem] = []
    for i in range(max((len(v) for v in by.values()), default=0)):
        out.extend(by[name][i] for name in order if i < len(by[name]))
    return out


def _limited(problems: list[BenchProblem], limit: int | None) -> list[BenchProblem]:
    if limit is not None and limit < 0:
        raise InputError(f"--limit must be >= 0, got {limit}")
    return problems if limit is None else problems[:limit]


def dataset_problems(path: str | os.PathLike, split: str = "test", limit: int | None = None) -> ProblemSet:
    """The ``split`` problems of an oracle dataset (all of them: ``split="all"``)."""
    data = read_dataset(path)
    if split not in ("train", "test", "all"):
        raise InputError(f"split must be train, test or all, got {split!r}")
    chosen = [p for p in range(len(data)) if split == "all" or data.split[p] == split]
    if not chosen:
        raise InputError(f"{path}: no {split} problems")
    problems = [
        BenchProblem(str(data.workspace[p]), int(data.index[p]), data.start[p].copy(), data.goal[p].copy(),
                     float(data.cost_ee_m[p]) if data.status[p] == "solved" else math.nan)
        for p in chosen
    ]
    ordered = interleave(problems, list(data.workspaces))
    return ProblemSet(f"dataset:{path}", dict(data.workspaces), tuple(_limited(ordered, limit)), data.settings.resolution_rad)


def fresh_problems(workspaces: list[Workspace], per: int, seed: int = 0, resolution: float = 0.01,
                   limit: int | None = None, backend: str = "fast", allow_trivial: bool = False,
                   queries: str = "uniform") -> ProblemSet:
    """``per`` seeded, reachable, non-trivial queries in each workspace.

    ``queries`` (:mod:`kgp.sampling.task_queries`): ``uniform`` (reachable pairs uniform in the joint limits), ``task``
    (stow start to a tool pose in the workspace's task regions) or ``mixed`` (odd indices task-like); the
    source is then ``fresh:task`` or ``fresh:mixed``.

    With ``allow_trivial`` a pair joined by a valid straight motion is kept too: uniform
    reachable pairs, the paper's protocol as far as it is described (about 70% of such
    pairs are trivial in the shipped workspaces); the source is then ``fresh+trivial``.

    Problem ``i`` of the ``w``-th workspace depends only on (seed, w, the
    workspace's layout): queries are drawn one after another from one
    generator per workspace, and reachability comes from a seeded roadmap;
    ``backend`` is the collision checker backend that decides validity.
    """
    if not 1 <= per <= MAX_FRESH_PER:
        raise InputError(f"--per must be an integer in [1, {MAX_FRESH_PER}] problems per workspace, got {per}")
    names = [w.name for w in workspaces]
    if len(set(names)) != len(names):
        raise InputError("every workspace of a benchmark needs its own name")
    check_queries(queries, workspaces)
    problems: list[BenchProblem] = []
    for w, workspace in enumerate(workspaces):
        rng = np.random.default_rng(np.random.SeedSequence([seed, w, _FRESH_STREAM]))
        with CollisionChecker(workspace, resolution=resolution, backend=backend) as checking:
            roadmap = Roadmap(checking, RoadmapConfig(nodes=ROADMAP_NODES, seed=int(rng.integers(2**31))))
            for i in range(per):
                if is_task_query(queries, i):
                    start, goal = task_pair(checking, rng, allow_trivial, roadmap)
                else:
                    start, goal = random_query(checking, rng, allow_trivial=allow_trivial, roadmap=roadmap)
                problems.append(BenchProblem(workspace.name, i, start, goal))
    ordered = interleave(problems, names)
    source = ("fresh" if queries == "uniform" else f"fresh:{queries}") + ("+trivial" if allow_trivial else "")
    # a resumed run must not mix protocols: the source is part of its settings
    return ProblemSet(source, {w.name: w for w in workspaces}, tuple(_limited(ordered, limit)), resolution)


def robot_content(name: str) -> bytes:
    """What decides the arm a workspace's ``robot`` names: a shipped robot's name, a URDF's bytes."""
    robot = get_robot(name)
    return robot.name.encode() if robot.shipped else read_bounded(robot.urdf_path, MAX_URDF_BYTES, "robot URDF", FormatError)


def file_problems(folder: str | os.PathLike, resolution: float = 0.01, limit: int | None = None,
                  backend: str = "fast") -> ProblemSet:
    """The problem files (``kgp-problem/1``) of ``folder``, each in its own workspace.

    Problems that share a workspace (by name; the same name must mean the same layout)
    are numbered in file-name order within it. A problem with a start or goal in collision
    in the ``backend`` is kept: every planner refuses it (status ``refused``, counted
    apart, as for a dataset), and :attr:`ProblemSet.refused` names its file. A malformed file
    (an end outside the joint limits included: the format holds them within) is refused in
    one line before anything runs. The
    source names the folder and a hash of every problem and workspace, so that a resumed
    run refuses a folder whose problems changed instead of mixing old rows with new ones.
    """
    import hashlib

    from kgp.world.problem import load_problem, problem_files

    digest = hashlib.sha256()
    workspaces: dict[str, Workspace] = {}
    checkers: dict[str, CollisionChecker] = {}
    problems: list[BenchProblem] = []
    refused: dict[tuple[str, int], str] = {}
    try:
        for path in problem_files(folder):
            problem = load_problem(path)
            workspace = problem.workspace
            known = workspaces.setdefault(workspace.name, workspace)
            if known.to_yaml() != workspace.to_yaml():
                raise InputError(f"{path}: workspace {workspace.name!r} differs from the one of that name another "
                                 "problem file uses; give each layout its own name")
            if workspace.name not in checkers:
                checkers[workspace.name] = CollisionChecker(workspace, resolution=resolution, backend=backend)
            index = sum(p.workspace == workspace.name for p in problems)
            reason = _refusal(checkers[workspace.name], problem.start, problem.goal)
            if reason:
                refused[(workspace.name, index)] = f"{path.name} ({workspace.name} #{index}): {reason}"
            problems.append(BenchProblem(workspace.name, index, problem.start.copy(), problem.goal.copy()))
            for text in (path.name, problem.to_yaml(), workspace.to_yaml()):
                digest.update(text.encode() + b"\0")
            digest.update(robot_content(workspace.robot) + b"\0")  # an edited URDF of the same path is another arm
            if workspace.tool is not None:  # and an edited tool file of the same path another tool
                digest.update(repr(workspace.tool.to_dict()).encode() + b"\0")
    finally:
        for checking in checkers.values():
            checking.close()
    kept = tuple(_limited(interleave(problems, list(workspaces)), limit))
    return ProblemSet(f"problems:{Path(folder)} (sha256 {digest.hexdigest()[:16]})", workspaces, kept, resolution,
                      tuple(refused[p.key] for p in kept if p.key in refused))


def _refusal(checker: CollisionChecker, start: np.ndarray, goal: np.ndarray) -> str:
    """Why every planner refuses the query (:func:`kgp.contract.result.query_problem`), with the touching pairs
    of an end in collision; ``""`` if none does."""
    reason = query_problem(checker, start, goal)
    if reason.endswith("in collision"):
        touching = sorted({f"{a}-{b}" for a, b, _ in checker.contacts(start if "start" in reason else goal)})
        reason += f" ({', '.join(touching)})" if touching else ""
    return reason
