"""The fast path of KGNet.predict (kgp.model.inference) against torch, the reference.

Agreement bound: 1e-5 rad on seeded random queries (every arch, with and without the worker's
arm, shared and per-graph workspaces with padded boxes, B = 1 .. 7, and the shipped models); the
largest difference seen is printed (``pytest -s``) and quoted in docs/model.md "Inference".
"""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
import torch

from kgp.learning.archs import ARCHS
from kgp.learning.graph import CORNERS
from kgp.model import KGNet, ModelConfig, inference, load_model
from kgp.planner.models import SHIPPED_MODELS, shipped_model_path

BOUND = 1e-5  # [rad]


def model_for(arch: str, seed: int = 0, hidden: int = 16, layers: int = 3, **kw) -> KGNet:
    torch.manual_seed(seed)
    return KGNet(ModelConfig(arch=arch, hidden=hidden, layers=layers, obstacle_mean=(0.3, 0.0, 0.1),
                             obstacle_std=(0.4, 0.5, 0.2), **kw, robot="ur5e")).eval()


def largest_difference(model: KGNet, rng: np.random.Generator, queries: int = 14, humans: int = 0) -> float:
    """Largest |fast - torch| [rad] over seeded random queries of B = 1 .. 7 graphs, half of them
    with a workspace per graph and padded boxes."""
    worst = 0.0
    for index in range(queries):
        batch = 1 + index % 7
        boxes = int(rng.integers(1, 6))
        current = rng.uniform(-np.pi, np.pi, (batch, 6))
        goal = rng.uniform(-np.pi, np.pi, (batch, 6))
        if index % 2:
            corners = rng.uniform(-1, 1, (batch, boxes, CORNERS, 3))
            mask = rng.random((batch, boxes)) < 0.7
            human = rng.uniform(-1, 1, (batch, humans, 3)) if humans else None
        else:
            corners, mask = rng.uniform(-1, 1, (boxes, CORNERS, 3)), None
            human = rng.uniform(-1, 1, (humans, 3)) if humans else None
        fast = model.predict(current, goal, corners, mask, human)
        assert fast.shape == (batch, 6) and fast.dtype == np.float64
        worst = max(worst, float(np.abs(fast - model.predict_torch(current, goal, corners, mask, human)).max()))
    return worst


@pytest.mark.parametrize("arch", sorted(ARCHS))
@pytest.mark.parametrize("humans", [0, 4])
def test_the_fast_path_agrees_with_torch_for_every_arch(arch, humans, rng):
    worst = 0.0
    for seed, (hidden, layers) in enumerate([(16, 3), (64, 3), (8, 1)]):
        model = model_for(arch, seed, hidden, layers, human_nodes=humans)
        assert model.fast_inference and inference.supported(model)
        worst = max(worst, largest_difference(model, rng, humans=humans))
    print(f"{arch} humans={humans}: largest |fast - torch| {worst:.2e} rad")
    assert worst <= BOUND


@pytest.mark.parametrize("name", sorted(SHIPPED_MODELS))
def test_the_fast_path_agrees_with_torch_on_the_shipped_models(name, rng):
    path = shipped_model_path(name)
    if not path.is_file():
        pytest.skip(f"this checkout ships no {name}")
    model = load_model(path, "ur5e")
    worst = largest_difference(model, rng, queries=140, humans=model.human_nodes)
    print(f"{name}: largest |fast - torch| {worst:.2e} rad")
    assert worst <= BOUND


def test_a_single_configuration_comes_back_unbatched(rng):
    model = model_for("residual-goal")
    q, g = rng.uniform(-np.pi, np.pi, (2, 6))
    corners = rng.uniform(-1, 1, (3, CORNERS, 3))
    single = model.predict(q, g, corners)
    assert single.shape == (6,)
    np.testing.assert_allclose(single, model.predict(q[None], g[None], corners)[0], atol=0)


def test_networks_the_fast_path_does_not_cover_run_through_torch(rng):
    """float64 weights (or a GPU) are outside the fast path: predict is then the torch path, bit for bit."""
    model = model_for("residual-goal").double()
    assert not inference.supported(model)
    q, g = rng.uniform(-np.pi, np.pi, (2, 2, 6))
    corners = rng.uniform(-1, 1, (3, CORNERS, 3))
    np.testing.assert_array_equal(model.predict(q, g, corners), model.predict_torch(q, g, corners))
    model.float()  # back to float32: covered again, and reading the converted weights
    assert inference.supported(model)
    assert np.abs(model.predict(q, g, corners) - model.predict_torch(q, g, corners)).max() <= BOUND


def test_the_switch_and_the_environment_variable(monkeypatch, rng):
    q, g = rng.uniform(-np.pi, np.pi, (2, 2, 6))
    corners = rng.uniform(-1, 1, (3, CORNERS, 3))
    model = model_for("residual-goal")
    fast = model.predict(q, g, corners)
    model.fast_inference = False
    off = model.predict(q, g, corners)
    np.testing.assert_array_equal(off, model.predict_torch(q, g, corners))
    assert np.abs(fast - off).max() <= BOUND
    monkeypatch.setenv(inference.TORCH_INFERENCE_ENV, "1")
    assert not model_for("residual-goal").fast_inference
    monkeypatch.setenv(inference.TORCH_INFERENCE_ENV, "0")
    assert model_for("residual-goal").fast_inference


def test_the_fast_path_sees_new_weights(rng):
    """The fast path copies the weights: an in-place update (an optimizer step) or load_state_dict must reach it."""
    model = model_for("residual-goal")
    q, g = rng.uniform(-np.pi, np.pi, (2, 2, 6))
    corners = rng.uniform(-1, 1, (3, CORNERS, 3))
    before = model.predict(q, g, corners)
    optimizer = torch.optim.SGD(model.parameters(), lr=0.1)
    torch.nn.functional.mse_loss(model.output.weight, torch.ones_like(model.output.weight)).backward()
    optimizer.step()
    after = model.predict(q, g, corners)
    assert np.abs(after - before).max() > 1e-4
    assert np.abs(after - model.predict_torch(q, g, corners)).max() <= BOUND
    model.load_state_dict(model_for("residual-goal", seed=5).state_dict())
    assert np.abs(model.predict(q, g, corners) - model_for("residual-goal", seed=5).predict_torch(q, g, corners)).max() <= BOUND


def test_the_plan_follows_the_workspace_and_the_batch_size(rng):
    """Alternating workspaces, arms and batch sizes never serves a stale plan."""
    model = model_for("residual-goal", human_nodes=4)
    corners = [rng.uniform(-1, 1, (k, CORNERS, 3)) for k in (2, 4)]
    arms = [rng.uniform(-1, 1, (4, 3)) for _ in range(2)]
    for index in range(12):
        batch = (1, 2, 5)[index % 3]
        q, g = rng.uniform(-np.pi, np.pi, (2, batch, 6))
        box, arm = corners[index % 2], arms[(index // 2) % 2]
        assert np.abs(model.predict(q, g, box, human=arm) - model.predict_torch(q, g, box, human=arm)).max() <= BOUND


def test_a_copy_keeps_no_cache_of_the_original(rng):
    """A copy's version counters start afresh: after as many in-place updates they equal the
    original's, so a copied cache would serve the original's weights."""
    model = model_for("residual-goal")
    q, g = rng.uniform(-np.pi, np.pi, (2, 2, 6))
    corners = rng.uniform(-1, 1, (3, CORNERS, 3))
    model.predict(q, g, corners)  # caches the weights under the original's versions
    for clone in (copy.deepcopy(model), pickle.loads(pickle.dumps(model))):
        with torch.no_grad():
            for mine, theirs in zip(clone.parameters(), model.parameters()):
                while mine._version < theirs._version:  # other weights under the same versions
                    mine.mul_(1.5)
        assert clone.weights_version() == model.weights_version()
        assert np.abs(clone.predict(q, g, corners) - clone.predict_torch(q, g, corners)).max() <= BOUND
