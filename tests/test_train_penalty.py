"""The training's sparse clearance penalty equals the dense one (value and gradient) on seeded configurations
in scene families with many boards and in a cell of cylinders and balls; the relative penalty charges only what
a prediction adds over its target."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from kgp.learning.clearance import penetration
from kgp.learning.distances import obstacle_arrays
from kgp.scenes import make_workspace
from kgp.train.penalty import ObstaclePenalty, bounding_radii
from kgp.world.workspace import load_workspace
from round_workspace import round_workspace

ASSETS = Path(__file__).parent / "assets"


def _workspaces():
    """A cage (20 boards) and a shelf (15) as `kgp workspace new --template cage --seed 3` / `shelf --seed 5` wrote
    them, a cell of cylinders and balls, the paper's cell."""
    return [load_workspace(ASSETS / "cage-3.yaml"), load_workspace(ASSETS / "shelf-5.yaml"), round_workspace(),
            make_workspace("disassembly", 1)]


def _boxes(workspaces):
    return tuple(torch.as_tensor(a) for a in obstacle_arrays(workspaces))


@pytest.mark.parametrize("margin", [0.0, 0.06])
def test_the_sparse_penalty_and_its_gradient_equal_the_dense_one(rng, margin):
    workspaces = _workspaces()
    boxes = _boxes(workspaces)
    sparse = ObstaclePenalty(boxes, "ur5e")
    ws = torch.as_tensor(rng.integers(0, len(workspaces), 600))
    q = torch.as_tensor(rng.uniform(-np.pi, np.pi, (600, 6)), dtype=torch.float64)
    q_sparse, q_dense = q.clone().requires_grad_(True), q.clone().requires_grad_(True)
    ours = sparse(q_sparse, ws, margin)
    base, centre, rotation, half, mask, kind = (a[ws] for a in boxes)
    dense = penetration(q_dense, base, centre, rotation, half, mask, margin, kind=kind, robot="ur5e")
    assert int((dense > 0).sum()) > 100  # the sample touches boards, cylinders and balls
    torch.testing.assert_close(ours, dense, rtol=1e-10, atol=1e-12)
    ours.sum().backward()
    dense.sum().backward()
    torch.testing.assert_close(q_sparse.grad, q_dense.grad, rtol=1e-9, atol=1e-12)


def test_bounding_balls_hold_their_obstacles(rng):
    workspaces = _workspaces()
    base, centre, rotation, half, mask, kind = _boxes(workspaces)
    bound = bounding_radii(half, kind)
    for w, workspace in enumerate(workspaces):
        for k, obstacle in enumerate(workspace.obstacles):
            corners = obstacle.corners() if obstacle.shape == "box" else None
            if corners is not None:
                far = np.linalg.norm(np.asarray(corners) - np.asarray(obstacle.center), axis=1).max()
                assert far <= float(bound[w, k]) + 1e-12
            assert float(bound[w, k]) > 0


def test_the_relative_penalty_charges_only_what_a_prediction_adds(rng):
    from kgp.model import KGNet, ModelConfig
    from kgp.train.loss import MotionTensors
    from kgp.train.motions import MotionSet

    workspaces = [load_workspace(ASSETS / "shelf-5.yaml")]
    targets = rng.uniform(-np.pi, np.pi, (400, 6))
    corners = np.asarray([o.corners() for o in workspaces[0].obstacles])[None]
    data = MotionSet(current=targets, target=targets, goal=targets, workspace=np.zeros(400, dtype=int),
                     offsets=np.arange(401), problem=np.arange(400), parent=np.arange(400), corners=corners,
                     box_mask=np.ones(corners.shape[:2], dtype=bool), boxes=obstacle_arrays(workspaces),
                     human_radii=np.zeros((1, 3)))
    tensors = MotionTensors(data, KGNet(ModelConfig(robot="ur5e")), torch.device("cpu"))
    idx = torch.arange(400)
    target = torch.as_tensor(targets, dtype=torch.float32)
    own = tensors.target_penalty(0.06)
    assert int((own > 0).sum()) > 20
    torch.testing.assert_close(tensors.excess_penalty(target, idx, 0.06), torch.zeros(400))  # the label itself: free
    moved = target + torch.as_tensor(rng.normal(0, 0.2, (400, 6)), dtype=torch.float32)
    excess = tensors.excess_penalty(moved, idx, 0.06)
    absolute = tensors.penalty(moved, idx, 0.06)
    assert bool((excess <= absolute + 1e-7).all())
    torch.testing.assert_close(excess, (absolute - own).clamp(min=0.0))
    assert int((excess > 0).sum()) > 0 and int(((excess == 0) & (absolute > 0)).sum()) > 0
