"""Repair among cylinders and spheres: the compiled gradient equals autograd, projection pushes out of the
round shapes, and every repaired state is valid for the pybullet checker."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from kgp.collision import CollisionChecker
from kgp.planner.repair import Projector, RepairOptions, repair

from round_workspace import round_workspace


@pytest.fixture(scope="module")
def round_cell():
    checker = CollisionChecker(round_workspace(), backend="pybullet")
    yield checker
    checker.close()


def _near_misses(checker, rng, count, step=0.3):
    frontiers, proposals = [], []
    while len(frontiers) < count:
        q = checker.robot.sample(rng)
        if not checker.is_valid(q):
            continue
        direction = rng.normal(size=6)
        p = q + step * direction / np.abs(direction).max()
        if checker.is_valid(p) and checker.is_motion_valid(q, p):
            continue
        frontiers.append(q)
        proposals.append(p)
    return np.array(frontiers), np.array(proposals)


def test_closed_form_gradient_equals_autograd_among_round_shapes(round_cell, rng):
    projector = Projector(round_cell, RepairOptions())
    q = round_cell.robot.sample(rng, 300)
    value, gradient = projector.penalty_and_gradient(q)
    x = torch.tensor(q, dtype=torch.float64, requires_grad=True)
    expected = projector.penalty(x)
    expected.sum().backward()
    assert (value > 0).sum() > 50
    np.testing.assert_allclose(value, expected.detach().numpy(), rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(gradient, x.grad.numpy(), rtol=1e-7, atol=1e-12)


def test_the_penalty_counts_cylinders_and_spheres(round_cell):
    """A configuration whose only contact is a cylinder (or sphere) has a positive penalty."""
    rng = np.random.default_rng(4)
    projector = Projector(round_cell, RepairOptions(margin_m=0.0, self_margin_m=0.0))
    seen = set()
    for q in round_cell.robot.sample(rng, 3000):
        contacts = round_cell.contacts(q)
        others = {other for _, other, _ in contacts}
        if len(others) == 1 and others <= {"pipe", "bar", "drum", "ball", "knob"} and min(d for *_, d in contacts) < -0.005:
            assert projector.penalty_and_gradient(q[None])[0][0] > 0, others
            seen |= others
    assert len(seen) >= 3


def test_repair_among_round_shapes_returns_only_states_pybullet_accepts(round_cell):
    rng = np.random.default_rng(12)
    projector = Projector(round_cell, RepairOptions())
    frontiers, proposals = _near_misses(round_cell, rng, 50)
    states, ok = repair(round_cell, projector, frontiers, proposals, np.zeros(len(frontiers), dtype=bool))
    assert ok.sum() >= 10
    for q0, q1, good, proposal in zip(frontiers, states, ok, proposals):
        if good:
            assert round_cell.is_valid(q1) and round_cell.is_motion_valid(q0, q1)
        else:
            np.testing.assert_array_equal(q1, proposal)
