"""Training: resampling, the train/validation split, the loss falling, exact resume and
``kgp train`` end to end, on small real oracle datasets (tests/learning_data.py)."""

from __future__ import annotations

import csv
import hashlib

import numpy as np
import pytest
import torch

from kgp.cli import _run
from kgp.errors import InputError, SettingsMismatchError
from kgp.files.formats import CHECKPOINT_KEYS, MODEL_FORMAT
from kgp.model import ModelConfig, load_model
from kgp.oracle.dataset import read_dataset
from kgp.train import BEST, LAST, LOG_COLUMNS, LOG_CSV, LOSS_PNG, TrainConfig, train
from kgp.train.motions import motion_set, split_motions
from kgp.train.targets import resample, resample_keeping_vertices
from learning_data import make_dataset

TINY = ModelConfig(arch="residual", hidden=8, layers=2, step=0.2, robot="ur5e")


@pytest.fixture(scope="module")
def dataset_path(tmp_path_factory):
    return make_dataset(tmp_path_factory.mktemp("oracle"), per=10, seed=3)


@pytest.mark.parametrize("step", [0.05, 0.13, 0.5])
def test_resample_keeps_ends_and_bounds_the_step(step, rng):
    for _ in range(20):
        path = np.cumsum(rng.uniform(-0.4, 0.4, (rng.integers(2, 6), 6)), axis=0)
        out = resample(path, step)
        np.testing.assert_array_equal(out[0], path[0])
        np.testing.assert_array_equal(out[-1], path[-1])
        gaps = np.linalg.norm(np.diff(out, axis=0), axis=1)
        assert gaps.max() <= step + 1e-12
        length = np.linalg.norm(np.diff(path, axis=0), axis=1).sum()
        assert len(out) - 1 == int(np.ceil(length / step - 1e-9))


@pytest.mark.parametrize("step", [0.05, 0.13, 0.5])
def test_vertex_keeping_resampling_stays_on_the_path(step, rng):
    """Every vertex is kept and every state lies on its own segment of the path (property, seeded)."""
    for _ in range(20):
        path = np.cumsum(rng.uniform(-0.4, 0.4, (rng.integers(2, 6), 6)), axis=0)
        out = resample_keeping_vertices(path, step)
        np.testing.assert_array_equal(out[0], path[0])
        np.testing.assert_array_equal(out[-1], path[-1])
        assert np.linalg.norm(np.diff(out, axis=0), axis=1).max() <= step + 1e-12
        kept = [int(np.flatnonzero((out == v).all(axis=1))[0]) for v in path]
        assert kept == sorted(kept)  # the vertices, in order
        for (i, j), a, b in zip(zip(kept[:-1], kept[1:]), path[:-1], path[1:]):
            t = (out[i:j + 1] - a) @ (b - a) / ((b - a) @ (b - a))
            np.testing.assert_allclose(out[i:j + 1], a + t[:, None] * (b - a), atol=1e-12)  # on the segment
            assert j - i == int(np.ceil(np.linalg.norm(b - a) / step - 1e-9))


def test_resampling_is_a_named_option(dataset_path):
    dataset = read_dataset(dataset_path)
    arc, kept = motion_set(dataset, 0.2), motion_set(dataset, 0.2, resampling="vertices")
    assert len(kept.current) >= len(arc.current)  # a kept vertex never saves a step
    with pytest.raises(Exception, match="--resampling must be one of"):
        TrainConfig(resampling="spline")


def test_only_the_train_split_is_learned_from(dataset_path):
    dataset = read_dataset(dataset_path)
    data = motion_set(dataset, 0.2)
    assert set(dataset.split[data.problem]) == {"train"}
    assert len(data) == int(np.sum(dataset.split == "train"))
    np.testing.assert_allclose(data.current[data.offsets[:-1]], dataset.start[data.problem])
    np.testing.assert_allclose(data.target[data.offsets[1:] - 1], dataset.goal[data.problem])
    train_idx, val_idx = split_motions(len(data), 0.25, seed=0)
    assert len(val_idx) >= 1 and not set(train_idx) & set(val_idx)
    assert sorted(np.concatenate([train_idx, val_idx])) == list(range(len(data)))


def test_reverse_adds_every_motion_backwards(dataset_path):
    dataset = read_dataset(dataset_path)
    forward, both = motion_set(dataset, 0.2), motion_set(dataset, 0.2, reverse=True)
    m = len(forward)
    assert len(both) == 2 * m and np.array_equal(both.problem[m:], forward.problem)
    for i in range(m):
        ahead = np.vstack([forward.current[forward.offsets[i]:forward.offsets[i + 1]], forward.target[forward.offsets[i + 1] - 1]])
        back = np.vstack([both.current[both.offsets[m + i]:both.offsets[m + i + 1]], both.target[both.offsets[m + i + 1] - 1]])
        np.testing.assert_array_equal(back, ahead[::-1])
        np.testing.assert_array_equal(both.goal[both.offsets[m + i]], forward.current[forward.offsets[i]])


def test_reverse_training_validates_on_the_same_forward_motions(dataset_path, tmp_path):
    config = TrainConfig(epochs=1, batch_size=4, seed=1, device="cpu", threads=1)
    plain = train(dataset_path, tmp_path / "plain", TINY, config)
    both = train(dataset_path, tmp_path / "both", TINY, TrainConfig(**{**config.__dict__, "reverse": True}))
    assert both.history[0].motions == 2 * plain.history[0].motions
    with pytest.raises(SettingsMismatchError, match="reverse"):
        train(dataset_path, tmp_path / "plain", TINY, TrainConfig(**{**config.__dict__, "epochs": 2, "reverse": True}), resume=True)


def test_loss_falls_and_checkpoints_load(dataset_path, tmp_path):
    result = train(dataset_path, tmp_path / "run", TINY, TrainConfig(epochs=6, batch_size=4, lr=1e-2, seed=1, device="cpu", threads=1),
                   command="kgp train --data x.h5")
    losses = [r.val_loss for r in result.history]
    assert losses[-1] < losses[0]
    raw = torch.load(tmp_path / "run" / LAST, weights_only=True)
    assert raw["format"] == MODEL_FORMAT and set(raw) <= set(CHECKPOINT_KEYS)
    assert raw["dataset"]["sha256"] == hashlib.sha256(dataset_path.read_bytes()).hexdigest()
    assert raw["epoch"] == 6 and len(raw["history"]) == 6 and raw["command"] == "kgp train --data x.h5"
    best = torch.load(tmp_path / "run" / BEST, weights_only=True)
    assert best["val_loss"] == min(losses)
    model = load_model(tmp_path / "run" / BEST, "ur5e")
    assert model.config.obstacle_std != (1.0, 1.0, 1.0), "feature statistics come from the data"


def test_resume_is_exact(dataset_path, tmp_path):
    config = TrainConfig(epochs=4, batch_size=3, lr=5e-3, seed=2, device="cpu", threads=1)
    whole = train(dataset_path, tmp_path / "whole", TINY, config)
    train(dataset_path, tmp_path / "split", TINY, TrainConfig(**{**config.to_dict(), "epochs": 2}))
    resumed = train(dataset_path, tmp_path / "split", ModelConfig(arch="paper", robot="ur5e"), config, resume=True)
    a = torch.load(tmp_path / "whole" / LAST, weights_only=True)
    b = torch.load(tmp_path / "split" / LAST, weights_only=True)
    assert a["state_dict"].keys() == b["state_dict"].keys()
    for key in a["state_dict"]:
        assert torch.equal(a["state_dict"][key], b["state_dict"][key]), key
    assert [r.val_loss for r in whole.history] == [r.val_loss for r in resumed.history]
    assert [r.train_loss for r in whole.history] == [r.train_loss for r in resumed.history]
    assert torch.equal(a["rng"]["torch"], b["rng"]["torch"]) and a["rng"]["numpy"] == b["rng"]["numpy"]


def test_refuses_to_clobber_or_resume_with_other_settings(dataset_path, tmp_path):
    config = TrainConfig(epochs=1, batch_size=4, seed=0, device="cpu", threads=1)
    train(dataset_path, tmp_path / "run", TINY, config)
    with pytest.raises(InputError, match="--resume"):
        train(dataset_path, tmp_path / "run", TINY, config)
    with pytest.raises(SettingsMismatchError, match="lr"):
        train(dataset_path, tmp_path / "run", TINY, TrainConfig(epochs=2, batch_size=4, lr=0.5, device="cpu", threads=1), resume=True)
    with pytest.raises(SettingsMismatchError, match="resampling"):  # other targets: not the same run
        train(dataset_path, tmp_path / "run", TINY,
              TrainConfig(epochs=2, batch_size=4, device="cpu", threads=1, resampling="vertices"), resume=True)
    other = make_dataset(tmp_path, per=5, seed=9, names=("small",))
    with pytest.raises(SettingsMismatchError, match="another dataset"):
        train(other, tmp_path / "run", TINY, TrainConfig(epochs=2, batch_size=4, device="cpu", threads=1), resume=True)


def test_cli_end_to_end(dataset_path, tmp_path, capsys):
    out = tmp_path / "runs" / "tiny"

    def args(epochs: int, *extra: str) -> list[str]:
        return ["train", "--data", str(dataset_path), "--out", str(out), "--epochs", str(epochs), "--batch-size", "4",
                "--hidden", "8", "--layers", "2", "--step", "0.2", "--device", "cpu", "--seed", "0", *extra]

    assert _run(args(2)) == 0
    for name in (LAST, BEST, LOG_CSV, LOSS_PNG):
        assert (out / name).is_file(), name
    assert (out / LOSS_PNG).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "validation loss" in capsys.readouterr().out
    assert _run(args(3)) == 2  # an existing run needs --resume or --force
    assert _run(args(3, "--resume")) == 0
    with open(out / LOG_CSV) as handle:
        rows = list(csv.DictReader(handle))
    assert [int(r["epoch"]) for r in rows] == [1, 2, 3] and tuple(rows[0]) == LOG_COLUMNS
    assert _run(args(1, "--arch", "nonsense", "--force")) == 2
    assert load_model(out / LAST, "ur5e").config.hidden == 8


def test_subgoals_add_prefixes_that_end_at_their_own_goal(dataset_path):
    dataset = read_dataset(dataset_path)
    full = motion_set(dataset, 0.2, reverse=True)
    data = motion_set(dataset, 0.2, reverse=True, subgoals=3, seed=5)
    assert data.full == len(full)
    long_enough = [i for i in range(len(full)) if full.offsets[i + 1] - full.offsets[i] >= 2]
    assert len(data) - data.full == 3 * len(long_enough)
    assert sorted(set(data.parent[data.full:])) == long_enough
    for j in range(data.full, len(data)):
        i = data.parent[j]
        a, b = data.offsets[j], data.offsets[j + 1]
        steps = b - a
        assert 1 <= steps < full.offsets[i + 1] - full.offsets[i]
        np.testing.assert_array_equal(data.current[a:b], full.current[full.offsets[i]:full.offsets[i] + steps])
        np.testing.assert_array_equal(data.target[a:b], full.target[full.offsets[i]:full.offsets[i] + steps])
        np.testing.assert_array_equal(data.goal[a:b], np.broadcast_to(data.target[b - 1], (steps, 6)))


class _Stop(Exception):
    pass


def test_subgoals_noise_and_cosine_resume_exactly_after_an_interruption(dataset_path, tmp_path):
    config = TrainConfig(epochs=4, batch_size=3, lr=5e-3, seed=2, device="cpu", threads=1, reverse=True,
                         subgoals=2, noise=0.05, schedule="cosine")
    whole = train(dataset_path, tmp_path / "whole", TINY, config)

    def interrupt(phase, done, total, loss):
        if phase.startswith("epoch 3/") and done == 2:
            raise _Stop

    with pytest.raises(_Stop):
        train(dataset_path, tmp_path / "split", TINY, config, progress=interrupt)
    resumed = train(dataset_path, tmp_path / "split", TINY, config, resume=True)
    assert [r.train_loss for r in whole.history] == [r.train_loss for r in resumed.history]
    assert [r.lr for r in whole.history] == pytest.approx([5e-3 * 0.5 * (1 + np.cos(np.pi * e / 4)) for e in range(4)])
    a = torch.load(tmp_path / "whole" / LAST, weights_only=True)["state_dict"]
    b = torch.load(tmp_path / "split" / LAST, weights_only=True)["state_dict"]
    assert all(torch.equal(a[k], b[k]) for k in a)
    # the prefixes of held-out motions are not trained on
    data = motion_set(read_dataset(dataset_path), TINY.step, reverse=True, subgoals=2, seed=2)
    forward = data.full // 2
    train_idx, _ = split_motions(forward, config.val_fraction, config.seed)
    both = np.concatenate([train_idx, train_idx + forward])
    assert whole.history[0].motions == len(both) + int(np.isin(data.parent[data.full:], both).sum())
    with pytest.raises(SettingsMismatchError, match="noise"):
        train(dataset_path, tmp_path / "split", TINY, TrainConfig(**{**config.to_dict(), "noise": 0.1}), resume=True)


def test_the_clearance_penalty_trains_and_is_recorded(dataset_path, tmp_path):
    config = TrainConfig(epochs=2, batch_size=4, lr=1e-2, seed=1, device="cpu", threads=1, clearance=1e4, clearance_margin=0.05)
    result = train(dataset_path, tmp_path / "clear", TINY, config)
    raw = torch.load(tmp_path / "clear" / LAST, weights_only=True)
    assert raw["training"]["clearance"] == 1e4 and raw["training"]["clearance_margin"] == 0.05
    plain = train(dataset_path, tmp_path / "plain", TINY, TrainConfig(**{**config.to_dict(), "clearance": 0.0}))
    # the training loss includes the penalty; the logged validation loss is the paper's alone
    assert result.history[0].train_loss > plain.history[0].train_loss
    assert result.history[0].val_loss != plain.history[0].val_loss
    with pytest.raises(SettingsMismatchError, match="clearance"):
        train(dataset_path, tmp_path / "clear", TINY, TrainConfig(**{**config.to_dict(), "epochs": 3, "clearance": 1.0}), resume=True)


@pytest.mark.parametrize("bad", [dict(subgoals=-1), dict(noise=-0.1), dict(schedule="step"), dict(clearance=-1.0),
                                 dict(clearance_margin=0.5), dict(self_clearance=-1.0)])
def test_bad_training_settings_are_refused(bad):
    with pytest.raises(InputError):
        TrainConfig(**bad)
