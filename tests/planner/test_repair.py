"""Repair of infeasible predictions (kgp.planner.repair): the gradient is right, the checker decides,
and the planners that repair still return only valid paths and never call OMPL."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
import torch

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.human import read_motion_csv
from kgp.oracle.dataset import read_dataset
from kgp.planner.kg import KGOptions
from kgp.planner.models import resolve_model
from kgp.planner.registry import make_planner
from kgp.planner.repair import Projector, RepairOptions, repair
from kgp.world.workspace import load_workspace
from repair_cases import assert_repaired_or_untouched, near_misses
from standin import StepToward

DATA = SHIPPED.parents[3] / "data" / "oracle-800.h5"


def pybullet_checker(workspace) -> CollisionChecker:
    """The pybullet reference checker (the default backend may be another one)."""
    if "backend" in inspect.signature(CollisionChecker).parameters:
        return CollisionChecker(workspace, backend="pybullet")
    return CollisionChecker(workspace)


@pytest.fixture(scope="module")
def cell():
    checker = pybullet_checker(load_workspace(SHIPPED / "train" / "ws05.yaml"))
    yield checker
    checker.close()


@pytest.fixture(scope="module")
def worker_cell():
    workspace = load_workspace(SHIPPED / "dynamic" / "ws01-worker.yaml")
    checker = pybullet_checker(workspace)
    motion = read_motion_csv(workspace.human.motion)
    yield checker, motion
    checker.close()


def autograd(projector: Projector, q: np.ndarray, pose=None) -> tuple[np.ndarray, np.ndarray]:
    x = torch.tensor(q, dtype=torch.float64, requires_grad=True)
    value = projector.penalty(x, pose)
    value.sum().backward()
    return value.detach().numpy(), x.grad.numpy()


def test_closed_form_gradient_equals_autograd(cell, worker_cell, rng):
    """The compiled penalty and gradient equal torch autograd of the same penalty (boxes, self, the arm)."""
    worker, motion = worker_cell
    for checker, pose in ((cell, None), (worker, motion.at(motion.start + 3.0))):
        projector = Projector(checker, RepairOptions())
        q = checker.robot.sample(rng, 200)
        value, gradient = projector.penalty_and_gradient(q, pose)
        expected_value, expected_gradient = autograd(projector, q, pose)
        assert (value > 0).sum() > 50  # most uniform configurations collide: the test sees the contact terms
        np.testing.assert_allclose(value, expected_value, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(gradient, expected_gradient, rtol=1e-7, atol=1e-12)


def test_projection_lowers_the_penalty_and_keeps_the_limits(cell, rng):
    projector = Projector(cell, RepairOptions())
    frontiers, proposals = near_misses(cell, rng, 40)
    before, _ = projector.penalty_and_gradient(proposals)
    moved = projector.project(proposals)
    after, _ = projector.penalty_and_gradient(moved)
    assert np.all(cell.robot.within_limits(moved))
    hot = before > 0
    assert hot.sum() >= 20 and np.all(after[hot] <= before[hot])
    assert (after[hot] == 0).mean() > 0.5
    clear = frontiers[projector.penalty_and_gradient(frontiers)[0] == 0]
    assert len(clear)
    np.testing.assert_array_equal(projector.project(clear), clear)  # nothing to push: left alone


@pytest.mark.parametrize("arm", [False, True])
def test_repair_never_returns_a_state_pybullet_refuses(cell, worker_cell, arm):
    """Property (seeded): every state repair accepts, and the motion to it, is valid for pybullet."""
    rng = np.random.default_rng(11 + arm)
    checker = cell
    if arm:
        checker, motion = worker_cell
        checker = checker.with_human(motion.at(motion.start + 7.5))
    projector = Projector(checker, RepairOptions())
    frontiers, proposals = near_misses(checker, rng, 60)
    feasible = np.zeros(len(frontiers), dtype=bool)
    states, ok = repair(checker, projector, frontiers, proposals, feasible)
    assert ok.sum() >= 10  # it repairs a good share of near misses
    assert_repaired_or_untouched(checker, frontiers, states, ok, proposals)


def test_repair_leaves_feasible_rows_alone(cell, rng):
    frontiers, proposals = near_misses(cell, rng, 4)
    feasible = np.array([True, False, True, False])
    states, ok = repair(cell, Projector(cell, RepairOptions()), frontiers, proposals, feasible)
    np.testing.assert_array_equal(states[feasible], proposals[feasible])
    assert ok[feasible].all()


def test_options_are_checked():
    with pytest.raises(Exception, match="fractions"):
        RepairOptions(fractions=(1.0, 0.0))
    with pytest.raises(Exception, match="budget"):
        KGOptions(repair_budget=-1)


@pytest.fixture(scope="module")
def test_problems():
    """24 of the 960 test problems of the shipped dataset (2 per workspace), pybullet checkers."""
    data = read_dataset(DATA)
    picks, seen = [], {}
    for p in np.flatnonzero(data.split == "test"):
        name = str(data.workspace[p])
        if seen.get(name, 0) < 2:
            seen[name] = seen.get(name, 0) + 1
            picks.append(int(p))
    checkers = {name: pybullet_checker(w) for name, w in data.workspaces.items()}
    yield [(checkers[str(data.workspace[p])], data.start[p], data.goal[p]) for p in picks]
    for checker in checkers.values():
        checker.close()


def test_repairing_planners_solve_more_and_every_path_is_valid(test_problems, monkeypatch):
    """With the shipped model, kg-b (repair) solves more than Algorithm 1 as written, every returned
    path passes pybullet's check end to end, and no pure-neural planner calls OMPL."""
    import kgp.contract.ompl

    def no_ompl(*args, **kwargs):
        raise AssertionError("a pure-neural planner called OMPL")

    monkeypatch.setattr(kgp.contract.ompl, "plan_ompl", no_ompl)  # kg-hybrid looks it up at call time
    model = resolve_model(None, "ur5e")
    solved = {}
    for name in ("kg-b-paper", "kg-b", "kg-a"):
        planner = make_planner(name, model=model)
        results = [planner.plan(checker, a, b, time_limit=5.0) for checker, a, b in test_problems]
        for (checker, a, b), result in zip(test_problems, results):
            if result.success:
                assert np.array_equal(result.waypoints[0], a) and np.array_equal(result.waypoints[-1], b)
                assert checker.first_invalid_segment(result.waypoints) is None
        solved[name] = sum(r.success for r in results)
        if name != "kg-b-paper":
            assert sum(r.repair_rounds for r in results) > 0
    assert solved["kg-b"] > solved["kg-b-paper"] + 3


def test_paper_planners_keep_algorithm_1():
    model = StepToward()
    paper = make_planner("kg-b-paper", model=model)
    assert paper.name == "kg-b-paper" and not paper.options.repair and paper.options.max_steps == 50
    assert make_planner("kg-b", model=model).options.repair
    assert make_planner("kg-a-paper", model=model).options.repair is False
