"""The motion generator: layers, the planner's numpy entry, checkpoints and their refusals."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from kgp.errors import FormatError, InputError
from kgp.files.formats import MODEL_FORMAT
from kgp.learning.archs import ARCHS
from kgp.learning.graph import CORNERS
from kgp.model import GraphConvolution, KGNet, ModelConfig, load_checkpoint, load_model, save_checkpoint


def small_model(arch: str = "residual", seed: int = 0, **kw) -> KGNet:
    torch.manual_seed(seed)
    return KGNet(ModelConfig(arch=arch, hidden=8, layers=2, **{"robot": "ur5e", **kw})).eval()


def test_layer_shapes_and_reset(rng):
    layer = GraphConvolution(3, 5)
    x = torch.randn(2, 7, 3)
    adjacency = torch.eye(7).expand(2, 7, 7)
    out = layer(x, adjacency)
    assert out.shape == (2, 7, 5) and torch.all(out >= 0)
    torch.manual_seed(1)
    layer.reset_parameters()
    first = layer.weight.detach().clone()
    torch.manual_seed(1)
    layer.reset_parameters()
    assert torch.equal(first, layer.weight)


@pytest.mark.parametrize("arch", sorted(ARCHS))
def test_predict_batches_forward_and_backward(arch, rng):
    model = small_model(arch)
    corners = rng.uniform(-1, 1, (4, CORNERS, 3))
    a, b = rng.uniform(-np.pi, np.pi, (2, 6))
    both = model.predict(np.stack([a, b]), np.stack([b, a]), corners)
    assert both.shape == (2, 6) and both.dtype == np.float64
    np.testing.assert_allclose(both[0], model.predict(a, b, corners), atol=1e-6)
    np.testing.assert_allclose(both[1], model.predict(b, a, corners), atol=1e-6)
    other = model.predict(a, b, corners + 0.3)  # the structure cache must not serve a stale workspace
    assert not np.allclose(other, both[0])


def test_the_paper_network_cannot_tell_a_configuration_from_its_reversal(rng):
    """The faithful ``paper`` arch: chain reversal (with the goal nodes reversed alike) is a graph
    automorphism and the read-out sums over all nodes, so f(q, g) = f(q[::-1], g[::-1]) for any
    weights. ``paper-joint`` reads the joint embeddings out in joint order and tells them apart."""
    corners = rng.uniform(-1, 1, (3, CORNERS, 3))
    q, g = rng.uniform(-np.pi, np.pi, (2, 5, 6))
    for seed in range(3):
        paper, fixed = small_model("paper", seed=seed), small_model("paper-joint", seed=seed)
        np.testing.assert_allclose(paper.predict(q, g, corners), paper.predict(q[:, ::-1], g[:, ::-1], corners), atol=1e-5)
        assert np.abs(fixed.predict(q, g, corners) - fixed.predict(q[:, ::-1], g[:, ::-1], corners)).max() > 1e-4


def test_residual_starts_near_the_current_state(rng):
    model = small_model("residual", step=0.05)
    q = rng.uniform(-1, 1, (3, 6))
    out = model.predict(q, -q, rng.uniform(-1, 1, (2, CORNERS, 3)))
    assert np.all(np.abs(out - q) < 1.0)


def test_checkpoint_round_trip(tmp_path, rng):
    model = small_model("paper", obstacle_mean=(0.1, 0.2, 0.3), obstacle_std=(1.0, 2.0, 3.0))
    path = tmp_path / "m.pt"
    save_checkpoint(path, model, epoch=3, history=[{"epoch": 1, "val_loss": 0.5}])
    raw = torch.load(path, weights_only=True)
    assert raw["format"] == MODEL_FORMAT and raw["robot"] == "ur5e" and raw["epoch"] == 3
    loaded = load_model(path, "ur5e")
    assert loaded.config == model.config
    q = rng.uniform(-1, 1, (2, 6))
    corners = rng.uniform(-1, 1, (3, CORNERS, 3))
    np.testing.assert_array_equal(loaded.predict(q, q[::-1], corners), model.predict(q, q[::-1], corners))
    assert not list(tmp_path.glob(".*.tmp")), "the atomic write leaves no temporary file"


def test_refuses_a_file_that_is_not_a_checkpoint(tmp_path):
    text = tmp_path / "notes.pt"
    text.write_text("hello")
    with pytest.raises(FormatError, match="not a readable kgp checkpoint"):
        load_model(text, "ur5e")
    other = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(3)}, other)
    with pytest.raises(FormatError, match="not a kgp checkpoint"):
        load_model(other, "ur5e")
    with pytest.raises(FormatError, match="no such checkpoint"):
        load_model(tmp_path / "missing.pt", "ur5e")


def test_refuses_a_truncated_checkpoint(tmp_path):
    path = tmp_path / "m.pt"
    save_checkpoint(path, small_model())
    data = path.read_bytes()
    for cut in (len(data) // 2, len(data) - 30):
        broken = tmp_path / f"cut{cut}.pt"
        broken.write_bytes(data[:cut])
        with pytest.raises(FormatError, match="truncated"):
            load_model(broken, "ur5e")


def test_refuses_another_robot(tmp_path):
    path = tmp_path / "m.pt"
    save_checkpoint(path, small_model(robot="ur10"))
    with pytest.raises(FormatError, match="robot 'ur10'"):
        load_model(path, "ur5e")
    assert load_checkpoint(path, robot=None)["robot"] == "ur10"


def test_refuses_objects_that_weights_only_cannot_load(tmp_path):
    path = tmp_path / "m.pt"
    torch.save({"format": MODEL_FORMAT, "thing": np.zeros(2, dtype=object)}, path)
    with pytest.raises(FormatError):
        load_model(path, "ur5e")


def test_config_validation():
    with pytest.raises(InputError, match="allowed"):
        ModelConfig(arch="transformer", robot="ur5e")
    with pytest.raises(InputError, match="step"):
        ModelConfig(step=0.0, robot="ur5e")
    config = ModelConfig(arch="paper", hidden=4, robot="ur5e")
    assert ModelConfig.from_dict(config.to_dict()) == config


@pytest.mark.parametrize("arch", sorted(ARCHS))
def test_predict_equals_the_dense_forward(arch, rng):
    from kgp.learning.graph import build_graph

    model = small_model(arch, obstacle_mean=(0.2, 0.0, 0.1), obstacle_std=(0.5, 0.5, 0.3), human_nodes=4)
    current = rng.uniform(-np.pi, np.pi, (2, 6))
    goal = current[::-1].copy()
    corners = rng.uniform(-1, 1, (3, CORNERS, 3))
    human = rng.uniform(-1, 1, (4, 3))
    graph = build_graph(current, goal, corners, human=np.broadcast_to(human, (2, 4, 3)).copy(), kind=model.config.spec.features, stats=model.config.stats,
                        degree=model.config.spec.degree)
    if model.near:  # the joint and goal nodes' near channels (kgp.model.near), as predict fills them
        from dataclasses import replace

        t = torch.as_tensor
        own = model.with_near(graph.features[:, :12], t(current, dtype=torch.float32), t(goal, dtype=torch.float32),
                              t(corners, dtype=torch.float32)[None].expand(2, -1, -1, -1), torch.ones(2, 3, dtype=torch.bool))
        graph = replace(graph, features=torch.cat([own, graph.features[:, 12:]], dim=1))
        with torch.no_grad():
            model.convs[0].weight[:, 13:] = 0.5  # channels that count
    with torch.no_grad():
        dense = model(graph, torch.as_tensor(current, dtype=torch.float32), torch.as_tensor(goal, dtype=torch.float32)).numpy()
    np.testing.assert_allclose(model.predict(current, goal, corners, human=human), dense, atol=1e-5)
    np.testing.assert_allclose(model.predict(current, goal, corners[None].repeat(2, 0), human=np.broadcast_to(human, (2, 4, 3))), dense, atol=1e-5)


def test_predict_sees_new_weights(rng):
    """predict caches per-workspace work; an optimizer step (in-place) must invalidate it."""
    model = small_model("residual-goal")
    q = rng.uniform(-1, 1, (2, 6))
    corners = rng.uniform(-1, 1, (2, CORNERS, 3))
    before = model.predict(q, q[::-1], corners)
    with torch.no_grad():
        model.convs[0].weight.add_(0.5)
    after = model.predict(q, q[::-1], corners)
    assert not np.allclose(before, after)
    fresh = small_model("residual-goal")
    fresh.load_state_dict(model.state_dict())
    np.testing.assert_allclose(after, fresh.predict(q, q[::-1], corners), atol=1e-6)


@pytest.mark.parametrize("arch", sorted(ARCHS))
def test_a_model_with_human_nodes_sees_the_arm_and_not_the_box_order(arch, rng):
    model = small_model(arch, human_nodes=4)
    assert model.human_nodes == 4
    corners = rng.uniform(-1, 1, (5, CORNERS, 3))
    q, goal = rng.uniform(-np.pi, np.pi, (2, 3, 6))
    arm = rng.uniform(-1, 1, (4, 3))
    base = model.predict(q, goal, corners, human=arm)
    moved = model.predict(q, goal, corners, human=arm + rng.normal(0.0, 0.2, arm.shape))
    assert np.all(np.abs(moved - base).max(axis=1) > 1e-7)
    # float32 sums in another order: the paper-feature archs' outputs reach ~10, so a relative tolerance too
    np.testing.assert_allclose(model.predict(q, goal, corners[rng.permutation(5)], human=arm), base, rtol=1e-6, atol=1e-6)
    per_graph = model.predict(q, goal, corners, human=np.broadcast_to(arm, (3, 4, 3)))
    np.testing.assert_allclose(per_graph, base, atol=1e-6)


def test_predict_refuses_a_missing_or_unexpected_arm(rng):
    corners = rng.uniform(-1, 1, (2, CORNERS, 3))
    q = rng.uniform(-1, 1, 6)
    with pytest.raises(InputError, match="trained with the worker's arm"):
        small_model(human_nodes=4).predict(q, q, corners)
    with pytest.raises(InputError, match=r"shape \(4, 3\)"):
        small_model(human_nodes=4).predict(q, q, corners, human=np.zeros((3, 3)))
    with pytest.raises(InputError, match="without a human"):
        small_model().predict(q, q, corners, human=np.zeros((4, 3)))
    assert small_model().human_nodes == 0
    with pytest.raises(InputError, match="human_nodes"):
        ModelConfig(human_nodes=-1, robot="ur5e")


def test_human_nodes_round_trip_and_old_checkpoints_load_with_none(tmp_path, rng):
    model = small_model(human_nodes=4)
    save_checkpoint(tmp_path / "h.pt", model)
    loaded = load_model(tmp_path / "h.pt", "ur5e")
    assert loaded.human_nodes == 4 and torch.load(tmp_path / "h.pt", weights_only=True)["config"]["human_nodes"] == 4
    q, arm, corners = rng.uniform(-1, 1, 6), rng.uniform(-1, 1, (4, 3)), rng.uniform(-1, 1, (2, CORNERS, 3))
    np.testing.assert_array_equal(loaded.predict(q, -q, corners, human=arm), model.predict(q, -q, corners, human=arm))
    old = small_model()
    save_checkpoint(tmp_path / "old.pt", old)
    raw = torch.load(tmp_path / "old.pt", weights_only=True)
    del raw["config"]["human_nodes"]  # as written before the key existed
    torch.save(raw, tmp_path / "old.pt")
    assert load_model(tmp_path / "old.pt", "ur5e").human_nodes == 0


def test_a_network_names_its_robot_and_an_old_checkpoint_config_without_one_reads_the_files(tmp_path):
    """ModelConfig.robot None is what a training run is asked for (it takes its dataset's); a network refuses it."""
    with pytest.raises(InputError, match="ModelConfig.robot must name it"):
        KGNet(ModelConfig(hidden=8, layers=1))
    path = tmp_path / "net.pt"
    save_checkpoint(path, KGNet(ModelConfig(hidden=8, layers=1, robot="ur5e")))
    data = torch.load(path, weights_only=False)
    del data["config"]["robot"]  # the robot is the file's own key too
    torch.save(data, path)
    assert load_model(path, "ur5e").config.robot == "ur5e"
