"""Repair among cylinders and spheres: the compiled gradient equals autograd, projection pushes out of the
round shapes, and every repaired state is valid for the pybullet checker."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from kgp.collision import CollisionChecker
from kgp.planner.repair import Projector, RepairOptions, repair
from repair_cases import assert_repaired_or_untouched, near_misses
from round_workspace import round_workspace


@pytest.fixture(scope="module")
def round_cell():
    checker = CollisionChecker(round_workspace(), backend="pybullet")
    yield checker
    checker.close()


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
    frontiers, proposals = near_misses(round_cell, rng, 50)
    states, ok = repair(round_cell, projector, frontiers, proposals, np.zeros(len(frontiers), dtype=bool))
    assert ok.sum() >= 10
    assert_repaired_or_untouched(round_cell, frontiers, states, ok, proposals)
