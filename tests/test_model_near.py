"""The ``rich-near`` channels (kgp.model.near): what each link has near it, checked against the robot's own geometry."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from kgp.collision import CollisionChecker
from kgp.learning.clearance import sphere_centres, sphere_model
from kgp.model import KGNet, ModelConfig
from kgp.model.near import NEAR_RANGE, boxes_from_corners, near_features
from kgp.world.obstacles import Box
from kgp.world.workspace import Workspace, load_workspace

ASSETS = Path(__file__).resolve().parent / "assets"
SHELF = ASSETS / "shelf-5.yaml"


def _inputs(workspace, q: np.ndarray):
    corners = torch.as_tensor(workspace.corners(), dtype=torch.float64)
    batch = len(q)
    return (torch.as_tensor(q, dtype=torch.float64), corners.unsqueeze(0).expand(batch, -1, -1, -1),
            torch.ones(batch, corners.shape[0], dtype=torch.bool))


def test_boxes_from_corners_give_back_the_boxes():
    rng = np.random.default_rng(0)
    boxes = [Box(f"b{i}", tuple(rng.uniform(-1, 1, 3)), tuple(rng.uniform(0.02, 0.6, 3)), tuple(rng.uniform(-3, 3, 3)))
             for i in range(20)]
    corners = torch.as_tensor(np.stack([b.corners() for b in boxes]))
    centre, rotation, half = boxes_from_corners(corners)
    for box, c, r, h in zip(boxes, centre.numpy(), rotation.numpy(), half.numpy()):
        assert np.allclose(c, box.center)
        assert np.allclose(2 * h, box.size)
        assert np.allclose(r, box.rotation)  # box to world, columns along the box's x, y, z


def test_proximity_is_the_least_clearance_of_each_links_spheres():
    workspace = load_workspace(SHELF)
    rng = np.random.default_rng(1)
    q = rng.uniform(-np.pi, np.pi, (200, 6))
    features = near_features(*_inputs(workspace, q), robot="ur5e")
    spheres = sphere_model("ur5e")
    points = sphere_centres(torch.as_tensor(q), robot="ur5e").numpy()  # (B, P, 3)
    # brute force: each sphere's distance to each box by sampling the box's signed distance in its own frame
    expected = np.full((len(q), 6), np.inf)
    for box in workspace.obstacles:
        local = (points - np.asarray(box.center)) @ box.rotation
        excess = np.abs(local) - np.asarray(box.size) / 2
        d = np.linalg.norm(np.maximum(excess, 0), axis=-1) + np.minimum(excess.max(axis=-1), 0) - spheres.radii
        for joint in range(6):
            on = np.minimum(spheres.links - 1, 5) == joint
            if on.any():
                expected[:, joint] = np.minimum(expected[:, joint], d[:, on].min(axis=1))
    weight = np.where(np.isfinite(expected), np.clip(1 - expected / NEAR_RANGE, 0, 1.5), 0)
    assert np.allclose(features[..., 0].numpy(), weight, atol=1e-9)
    # the direction is a unit vector wherever the link is in range, zero elsewhere
    norms = np.linalg.norm(features[..., 1:4].numpy(), axis=-1)
    assert np.allclose(norms, features[..., 0].numpy(), atol=1e-9)


def test_a_link_touching_an_obstacle_has_proximity_of_about_one():
    workspace = load_workspace(SHELF)
    checker = CollisionChecker(workspace, backend="fast")
    alone = CollisionChecker(Workspace(name="alone", obstacles=(), base=workspace.base, robot=workspace.robot), backend="fast")
    rng = np.random.default_rng(2)
    q = rng.uniform(-np.pi, np.pi, (600, 6))
    # refused among the boxes, accepted with none: the arm touches a box
    touching = np.array([not checker.is_valid(x) and alone.is_valid(x) for x in q])
    free = np.array([checker.is_valid(x) for x in q])
    features = near_features(*_inputs(workspace, q), robot="ur5e")[..., 0].numpy().max(axis=1)
    assert touching.sum() > 50 and free.sum() > 50
    # the spheres cover the capsules to within 3.2% of their radius: a touching link is within ~2 mm (w >= 0.99)
    assert np.mean(features[touching] >= 0.99) > 0.95
    assert np.mean(features[free] < 1.0) > 0.99  # a free configuration keeps every sphere out (but where a sphere
    # of the cover pokes out of its capsule by less than 3.2% of its radius: none here)


def test_the_escape_rate_is_the_derivative_of_the_weighted_clearance():
    workspace = load_workspace(SHELF)
    rng = np.random.default_rng(3)
    q, corners, mask = _inputs(workspace, rng.uniform(-np.pi, np.pi, (60, 6)))
    base = near_features(q, corners, mask, robot="ur5e")
    inside = (base[..., 0] > 0) & (base[..., 0] < 1.5)
    unclamped = (base[..., 0] < 1.5).all(dim=1)  # a link deep in a box (w held at 1.5) has no derivative of w
    assert unclamped.sum() > 40
    eps = 1e-6
    for joint in range(5):  # the last joint turns the wrist's spheres about their own axis
        moved = q.clone()
        moved[:, joint] += eps
        after = near_features(moved, corners, mask, robot="ur5e")
        # w = 1 - c / R: dc/dq = -R dw/dq; the rate weighs each link's dc/dq by its w
        numeric = (-NEAR_RANGE * (after[..., 0] - base[..., 0]) / eps * base[..., 0] * inside).sum(dim=1)
        assert torch.allclose(numeric[unclamped], base[unclamped, joint, 4], atol=1e-4), joint


def test_far_obstacles_and_padded_slots_leave_the_channels_at_zero():
    far = Workspace(name="far", obstacles=(Box("far", (5.0, 5.0, 5.0), (0.1, 0.1, 0.1)),), robot="ur5e")
    q = np.random.default_rng(4).uniform(-np.pi, np.pi, (30, 6))
    q_t, corners, mask = _inputs(far, q)
    assert torch.count_nonzero(near_features(q_t, corners, mask, robot="ur5e")) == 0
    near = load_workspace(SHELF)
    _, close, _ = _inputs(near, q)
    assert torch.count_nonzero(near_features(q_t, close, torch.zeros_like(mask[:, :1]).expand(-1, close.shape[1]),
                                             robot="ur5e")) == 0


def test_a_near_network_started_at_zero_weights_predicts_as_the_plain_one():
    """kgp train --init M --arch residual-goal-near widens M: the new channels' weights start at zero."""
    from kgp.train.checkpoint import _widened

    torch.manual_seed(0)
    plain = KGNet(ModelConfig(arch="residual-goal", hidden=16, layers=2, robot="ur5e"))
    checkpoint = {"config": plain.config.to_dict(), "state_dict": plain.state_dict()}
    widened = _widened(checkpoint, ModelConfig(arch="residual-goal-near", robot="ur5e"))
    near = KGNet(ModelConfig.from_dict(widened["config"]))
    near.load_state_dict(widened["state_dict"])
    assert near.near and not plain.near
    workspace = load_workspace(SHELF)
    rng = np.random.default_rng(5)
    q, g = rng.uniform(-2, 2, (2, 6)), rng.uniform(-2, 2, (2, 6))
    assert np.allclose(near.predict(q, g, workspace.corners(), base=workspace.base), plain.predict(q, g, workspace.corners()),
                       atol=1e-5)
    # with weights on the channels the network does read them
    with torch.no_grad():
        near.convs[0].weight[:, 13:] = 1.0
    assert not np.allclose(near.predict(q, g, workspace.corners(), base=workspace.base), plain.predict(q, g, workspace.corners()),
                           atol=1e-3)
    # any other pair of archs is left as it is
    assert _widened(checkpoint, ModelConfig(arch="residual", robot="ur5e")) is checkpoint


@pytest.mark.parametrize("noise", [0.0, 0.05])
def test_training_a_near_network_reads_the_channels_of_each_sample(tmp_path, noise):
    from kgp.train import TrainConfig, train
    from learning_data import make_dataset

    data = make_dataset(tmp_path, per=6, seed=4)
    config = TrainConfig(epochs=1, batch_size=4, device="cpu", threads=1, seed=3, noise=noise)
    result = train(data, tmp_path / "run", ModelConfig(arch="residual-goal-near", hidden=8, layers=2, step=0.2, robot="ur5e"), config)
    assert np.isfinite(result.best_val_loss)


def test_the_training_cache_holds_each_samples_own_channels(tmp_path):
    from kgp.oracle.dataset import read_dataset
    from kgp.train.loss import MotionTensors
    from kgp.train.motions import motion_set
    from learning_data import make_dataset

    data = motion_set(read_dataset(make_dataset(tmp_path, per=6, seed=5)), step=0.2, reverse=True)
    model = KGNet(ModelConfig(arch="residual-goal-near", hidden=8, layers=2, step=0.2, robot="ur5e"))
    tensors = MotionTensors(data, model, torch.device("cpu"))
    current, goal = tensors._all_near()
    at = tensors.workspace
    args = (tensors.corners[at], tensors.box_mask[at], tensors.boxes[0][at])
    assert torch.allclose(current, near_features(tensors.current, *args, robot="ur5e"))
    assert torch.allclose(goal, near_features(tensors.goal, *args, robot="ur5e"))
    assert torch.count_nonzero(current[..., 0]) > 0


def test_the_fast_path_computes_the_near_network_as_torch_does():
    torch.manual_seed(1)
    model = KGNet(ModelConfig(arch="residual-goal-near", hidden=16, layers=3, robot="ur5e"))
    with torch.no_grad():
        model.convs[0].weight[:, 13:] = torch.randn(16, 5)  # the channels matter
    workspace = load_workspace(SHELF)
    rng = np.random.default_rng(6)
    for _ in range(5):
        q, g = rng.uniform(-2, 2, (2, 6)), rng.uniform(-2, 2, (2, 6))
        fast = model.predict(q, g, workspace.corners(), base=workspace.base)
        reference = model.predict_torch(q, g, workspace.corners(), base=workspace.base)
        assert np.allclose(fast, reference, atol=2e-5)
    assert model.compiled_arrays(workspace.corners()) is None  # kg-b-fast's compiled loop gives no near channels
