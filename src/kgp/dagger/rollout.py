"""Rolling a neural planner out and choosing the states to label (steps 1 and 2 of a round)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.oracle.dataset import OracleDataset

#: Tag of the random stream that picks the rollout problems and the repaired states.
STREAM = 0xDA66E5


@dataclass(frozen=True)
class Visit:
    """One frontier state of a rollout.

    Attributes:
        state: the frontier the network predicted from [rad], (6,).
        target: what that branch aimed at [rad], (6,).
        step: planning step (from 0).
        branch: 0 forward (from the start), 1 backward (from the goal).
        feasible: the prediction was feasible as predicted.
        accepted: the prediction (repaired if needed) was accepted.
    """

    state: np.ndarray
    target: np.ndarray
    step: int
    branch: int
    feasible: bool
    accepted: bool


@dataclass(frozen=True)
class Rollout:
    """A planner's attempt at one problem and every step it took.

    Attributes:
        status: the planner's result status (``solved``, ``failed``, ``timeout``, ...).
        repair_rounds: planning steps that went through repair.
        visits: every frontier of every planning step, in order.
    """

    status: str
    repair_rounds: int
    visits: tuple[Visit, ...]


def roll_out(planner, checker: CollisionChecker, start: np.ndarray, goal: np.ndarray, time_limit: float) -> Rollout:
    """Plan ``start`` -> ``goal`` with the neural ``planner``, recording its visits through ``planner.observer``."""
    visits: list[Visit] = []
    step = [0]

    def observe(frontiers, targets, feasible, accepted) -> None:
        for branch in range(len(frontiers)):
            visits.append(Visit(np.array(frontiers[branch], dtype=float), np.array(targets[branch], dtype=float), step[0],
                                branch, bool(feasible[branch]), bool(accepted[branch])))
        step[0] += 1

    planner.observer = observe
    try:
        result = planner.plan(checker, start, goal, time_limit=time_limit)
    finally:
        planner.observer = None
    return Rollout(status_text(result.status), int(result.repair_rounds), tuple(visits))


def choose_states(rollout: Rollout, count: int, rng: np.random.Generator) -> list[Visit]:
    """Up to ``count`` visits to label: the unrepairable ones first, then seeded among those repaired.

    Returned in the order of the rollout (step, then branch). A visit whose prediction was
    feasible as predicted is never chosen: the network already steers well from there.
    """
    failed = [v for v in rollout.visits if not v.feasible and not v.accepted]
    repaired = [v for v in rollout.visits if not v.feasible and v.accepted]
    chosen = failed[-count:]  # the last ones are where the rollout stopped
    room = count - len(chosen)
    if room > 0 and repaired:
        picks = rng.choice(len(repaired), size=min(room, len(repaired)), replace=False)
        chosen += [repaired[i] for i in sorted(picks)]
    return sorted(chosen, key=lambda v: (v.step, v.branch))


def rollout_problems(dataset: OracleDataset, count: int, seed: int, number: np.ndarray | None = None) -> np.ndarray:
    """Indices of ``count`` train-split problems of the oracle's own (round ``number`` 0; all if fewer),
    a seeded choice, in dataset order. Earlier rounds' labels start mid-way and are not rolled out."""
    own = np.ones(len(dataset), dtype=bool) if number is None else np.asarray(number) == 0
    train = np.flatnonzero((dataset.split == "train") & own)
    if len(train) == 0:
        raise InputError("the dataset holds no train-split problem of the oracle's own to roll out")
    rng = np.random.default_rng([seed, STREAM, 0])
    return np.sort(rng.permutation(train)[: min(count, len(train))])


def label_seed(seed: int, round_: int, problem: int, slot: int) -> int:
    """The per-label seed (a non-negative int64) stored with the new problem."""
    state = np.random.SeedSequence([seed, STREAM, round_, problem, slot]).generate_state(1, np.uint64)[0]
    return int(state >> np.uint64(1))


def status_text(status) -> str:
    """A result status as the dataset's text (an enum member's value, or the text itself)."""
    return str(getattr(status, "value", status))
