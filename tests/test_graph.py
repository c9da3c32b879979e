"""The graph constructor: the paper's directional adjacency, its normalisation, padding
and the invariances the network inherits from it (seeded property checks)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from kgp.learning.archs import ARCHS
from kgp.learning.graph import (
    CORNERS,
    FEATURES,
    FIRST_OBSTACLE,
    JOINTS,
    build_graph,
    node_count,
    normalized_adjacency,
    structure,
)
from kgp.model import KGNet, ModelConfig

ARCH_NAMES = sorted(ARCHS)


def random_inputs(rng: np.random.Generator, batch: int, boxes: int, humans: int = 0):
    current = rng.uniform(-np.pi, np.pi, (batch, 6))
    goal = rng.uniform(-np.pi, np.pi, (batch, 6))
    corners = rng.uniform(-1.0, 1.0, (batch, boxes, CORNERS, 3))
    human = rng.uniform(-1.0, 1.0, (batch, humans, 3)) if humans else None
    return current, goal, corners, human


def double_model(arch: str, seed: int = 0, hidden: int = 8, layers: int = 3) -> KGNet:
    torch.manual_seed(seed)
    config = ModelConfig(arch=arch, hidden=hidden, layers=layers, obstacle_mean=(0.1, -0.2, 0.3), obstacle_std=(0.5, 0.6, 0.7), robot="ur5e")
    return KGNet(config).double().eval()


def graph_of(model: KGNet, current, goal, corners, box_mask=None, human=None):
    return build_graph(current, goal, corners, box_mask, human, model.config.spec.features, model.config.stats, torch.float64,
                       model.config.spec.degree)


def dense_embeddings(model: KGNet, graph) -> np.ndarray:
    """Node embeddings after the model's last layer on the graph's dense adjacency, (B, N, hidden):
    the paper's layer stack, as :meth:`KGNet.forward` runs it before the read-out."""
    h = graph.features
    with torch.no_grad():
        for conv in model.convs:
            h = conv(h, graph.adjacency)
    return h.numpy()


def output(model: KGNet, current, goal, corners, box_mask=None, human=None) -> np.ndarray:
    graph = graph_of(model, current, goal, corners, box_mask, human)
    with torch.no_grad():
        return model(graph, torch.as_tensor(current, dtype=torch.float64), torch.as_tensor(goal, dtype=torch.float64)).numpy()


def test_hand_built_tiny_graph_matches_the_formula():
    """One box, one human joint: N = 12 + 8 + 1 = 21; degrees counted by hand."""
    a_hat = normalized_adjacency(torch.ones(1, 1, dtype=torch.bool), humans=1, dtype=torch.float64)[0].numpy()
    assert a_hat.shape == (21, 21)
    # Row sums of A + I: end joints 1 (self) + 1 (chain) + 6 goal + 8 corners + 1 human = 17, inner joints 18.
    degree = np.array([17, 18, 18, 18, 18, 17] + [1] * 15, dtype=float)
    a = np.zeros((21, 21))
    for i in range(5):
        a[i, i + 1] = a[i + 1, i] = 1
    a[:6, 6:] = 1
    expected = (a + np.eye(21)) / np.sqrt(degree[:, None] * degree[None, :])
    np.testing.assert_allclose(a_hat, expected, rtol=0, atol=1e-15)
    assert a_hat[0, 1] == pytest.approx(1 / np.sqrt(17 * 18))
    assert a_hat[0, 6] == pytest.approx(1 / np.sqrt(17))  # goal -> joint
    assert a_hat[0, 12] == pytest.approx(1 / np.sqrt(17))  # corner -> joint
    assert a_hat[0, 20] == pytest.approx(1 / np.sqrt(17))  # human -> joint
    assert a_hat[0, 2] == 0  # joints 1 and 3 are not neighbours
    # Nothing flows out of the joints: goal, corner and human rows hold only their self-loop.
    np.testing.assert_array_equal(a_hat[6:], np.eye(21)[6:])


def test_the_papers_degree_counts_the_senders():
    """The paper's D~_mm = sum_i A~_mi over its sender-row matrix: a goal / corner / human node
    sends to 6 joints (degree 7), an end joint to 1 neighbour (2), an inner joint to 2 (3)."""
    a_hat = normalized_adjacency(torch.ones(1, 1, dtype=torch.bool), humans=1, dtype=torch.float64, degree="senders")[0].numpy()
    degree = np.array([2, 3, 3, 3, 3, 2] + [7] * 15, dtype=float)
    a = np.zeros((21, 21))
    for i in range(5):
        a[i, i + 1] = a[i + 1, i] = 1
    a[:6, 6:] = 1
    np.testing.assert_allclose(a_hat, (a + np.eye(21)) / np.sqrt(degree[:, None] * degree[None, :]), rtol=0, atol=1e-15)
    assert a_hat[6, 6] == pytest.approx(1 / 7) and a_hat[0, 6] == pytest.approx(1 / np.sqrt(14))


@pytest.mark.parametrize("boxes,humans", [(0, 0), (3, 0), (2, 4)])
def test_structure_is_directional(boxes, humans):
    a = structure(boxes, humans).numpy()
    n = node_count(boxes, humans)
    assert a.shape == (n, n)
    assert a[JOINTS:].sum() == 0  # only joint rows receive
    assert np.all(a[:JOINTS, JOINTS:] == 1)
    assert np.all(np.diag(a) == 0)


def test_padded_boxes_have_no_edges(rng):
    mask = torch.tensor([[True, False, True]])
    a_hat = normalized_adjacency(mask).numpy()[0]
    padded = slice(FIRST_OBSTACLE + CORNERS, FIRST_OBSTACLE + 2 * CORNERS)
    assert np.all(a_hat[:, padded][:JOINTS] == 0)
    np.testing.assert_allclose(a_hat[padded, padded], np.eye(CORNERS))
    unpadded = normalized_adjacency(torch.ones(1, 2, dtype=torch.bool)).numpy()[0]
    keep = np.r_[0:FIRST_OBSTACLE + CORNERS, FIRST_OBSTACLE + 2 * CORNERS : FIRST_OBSTACLE + 3 * CORNERS]
    np.testing.assert_allclose(a_hat[np.ix_(keep, keep)], unpadded, atol=1e-7)


@pytest.mark.parametrize("arch", ARCH_NAMES)
def test_feature_width_is_common_and_zero_padded(arch, rng):
    model = double_model(arch)
    current, goal, corners, human = random_inputs(rng, 2, 3, humans=2)
    graph = graph_of(model, current, goal, corners, human=human)
    assert graph.features.shape == (2, node_count(3, 2), FEATURES[model.config.spec.features])
    if arch == "paper":
        f = graph.features.numpy()
        np.testing.assert_allclose(f[:, :JOINTS, 0], current)
        np.testing.assert_allclose(f[:, JOINTS:FIRST_OBSTACLE, 0], goal)
        assert np.all(f[:, :FIRST_OBSTACLE, 1:] == 0)
        np.testing.assert_allclose(f[:, FIRST_OBSTACLE:-2], corners.reshape(2, -1, 3))
        np.testing.assert_allclose(f[:, -2:], human)


@pytest.mark.parametrize("arch", ARCH_NAMES)
def test_information_flows_into_the_joints_only(arch, rng):
    model = double_model(arch)
    current, goal, corners, human = random_inputs(rng, 3, 2, humans=2)
    base = dense_embeddings(model, graph_of(model, current, goal, corners, human=human))

    moved = corners.copy()
    moved[:, 1, 4] += rng.uniform(0.05, 0.2, 3)
    after = dense_embeddings(model, graph_of(model, current, goal, moved, human=human))
    assert np.all(np.abs(after[:, :JOINTS] - base[:, :JOINTS]).max(axis=(1, 2)) > 1e-9), "an obstacle must reach the joints"
    np.testing.assert_array_equal(after[:, JOINTS:FIRST_OBSTACLE], base[:, JOINTS:FIRST_OBSTACLE])

    human2 = human + 0.1
    after = dense_embeddings(model, graph_of(model, current, goal, corners, human=human2))
    assert np.all(np.abs(after[:, :JOINTS] - base[:, :JOINTS]).max(axis=(1, 2)) > 1e-9), "the human must reach the joints"

    bent = current.copy()
    bent[:, 2] += 0.3
    after = dense_embeddings(model, graph_of(model, bent, goal, corners, human=human))
    assert np.all(np.abs(after[:, :JOINTS] - base[:, :JOINTS]).max(axis=(1, 2)) > 1e-9)
    np.testing.assert_array_equal(after[:, JOINTS:], base[:, JOINTS:])  # goal, obstacle, human nodes untouched


@pytest.mark.parametrize("arch", ARCH_NAMES)
def test_output_is_invariant_to_box_and_corner_order(arch, rng):
    model = double_model(arch)
    current, goal, corners, _ = random_inputs(rng, 4, 5)
    base = output(model, current, goal, corners)
    boxes = corners[:, rng.permutation(5)]
    np.testing.assert_allclose(output(model, current, goal, boxes), base, rtol=0, atol=1e-12)
    inside = corners[:, :, rng.permutation(CORNERS)]
    np.testing.assert_allclose(output(model, current, goal, inside), base, rtol=0, atol=1e-12)


@pytest.mark.parametrize("arch", ARCH_NAMES)
def test_human_nodes_matter_and_box_order_still_does_not(arch, rng):
    """With the worker's arm (4 joint nodes): moving it changes the output, permuting boxes does not."""
    model = double_model(arch)
    current, goal, corners, human = random_inputs(rng, 4, 5, humans=4)
    base = output(model, current, goal, corners, human=human)
    moved = human + rng.normal(0.0, 0.2, human.shape)
    assert np.all(np.abs(output(model, current, goal, corners, human=moved) - base).max(axis=1) > 1e-9)
    boxes = corners[:, rng.permutation(5)]
    np.testing.assert_allclose(output(model, current, goal, boxes, human=human), base, rtol=0, atol=1e-12)


@pytest.mark.parametrize("arch", ARCH_NAMES)
def test_padded_batch_equals_unbatched(arch, rng):
    """Graphs with 1, 3 and 5 boxes, padded to 6 in scattered slots, versus one at a time."""
    model = double_model(arch)
    counts = [1, 3, 5]
    current = rng.uniform(-np.pi, np.pi, (3, 6))
    goal = rng.uniform(-np.pi, np.pi, (3, 6))
    singles, padded, mask = [], rng.uniform(-5, 5, (3, 6, CORNERS, 3)), np.zeros((3, 6), bool)
    for i, k in enumerate(counts):
        boxes = rng.uniform(-1, 1, (k, CORNERS, 3))
        singles.append(output(model, current[i : i + 1], goal[i : i + 1], boxes[None])[0])
        slots = np.sort(rng.choice(6, k, replace=False))
        padded[i, slots] = boxes
        mask[i, slots] = True
    batched = output(model, current, goal, padded, mask)
    np.testing.assert_allclose(batched, np.stack(singles), rtol=0, atol=1e-12)


def test_float32_padding_matches_too(rng):
    model = double_model("residual").float()
    current, goal, corners, _ = random_inputs(rng, 2, 2)
    one = model.predict(current[0], goal[0], corners[0])
    padded = np.concatenate([corners, rng.uniform(-1, 1, (2, 1, CORNERS, 3))], axis=1)
    both = model.predict(current, goal, padded, box_mask=np.array([[True, True, False]] * 2))
    np.testing.assert_allclose(both[0], one, atol=1e-5)


@pytest.mark.parametrize("arch", ARCH_NAMES)
def test_structured_propagation_equals_the_dense_product(arch, rng):
    """The fast path the trainer and planner use is the paper's A_hat product, exactly."""
    model = double_model(arch)
    current, goal, corners, human = random_inputs(rng, 5, 4, humans=3)
    mask = rng.random((5, 4)) < 0.6
    graph = graph_of(model, current, goal, corners, mask, human)
    with torch.no_grad():
        dense = model(graph, torch.as_tensor(current), torch.as_tensor(goal)).numpy()
        own = 2 * JOINTS  # the current-joint and goal nodes come first; the trainer's grouped path, one group a graph
        fast = model.propagate_grouped(graph.features[:, :own], graph.features[:, own:], graph.mask[:, own:],
                                       torch.arange(len(current)), torch.as_tensor(current), torch.as_tensor(goal)).numpy()
    np.testing.assert_allclose(fast, dense, rtol=0, atol=1e-12)


def test_the_paper_network_cannot_tell_goal_joints_apart(rng):
    """Documents a limit of the paper's design (docs/model.md): every goal node feeds every
    joint node alike and the read-out sums, so only the multiset of goal values matters."""
    current, goal, corners, _ = random_inputs(rng, 3, 2)
    shuffled = goal[:, rng.permutation(6)]
    paper = double_model("paper")
    np.testing.assert_allclose(output(paper, current, shuffled, corners), output(paper, current, goal, corners), atol=1e-12)
    rich = double_model("residual-goal")
    assert not np.allclose(output(rich, current, shuffled, corners), output(rich, current, goal, corners))
