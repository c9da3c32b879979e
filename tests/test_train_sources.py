"""Several oracle datasets trained on as one (``kgp train --data A --data B``)."""

from __future__ import annotations

import pytest

from kgp.errors import InputError, SettingsMismatchError
from kgp.model import ModelConfig
from kgp.oracle.dataset import read_dataset
from kgp.train import TrainConfig, train
from kgp.train.motions import motion_set
from kgp.train.sources import read_training_data
from learning_data import make_dataset

TINY = ModelConfig(arch="residual", hidden=8, layers=2, step=0.2, robot="ur5e")


@pytest.fixture(scope="module")
def two(tmp_path_factory):
    a = make_dataset(tmp_path_factory.mktemp("a"), per=6, seed=1, names=("ws01",))
    b = make_dataset(tmp_path_factory.mktemp("b"), per=5, seed=2, names=("small",))
    return a, b


def test_several_files_are_their_problems_and_workspaces_in_order(two):
    a, b = two
    combined, source = read_training_data([a, b])
    first, second = read_dataset(a), read_dataset(b)
    assert list(combined.workspaces) == ["ws01", "small"] and len(combined) == len(first) + len(second)
    assert (combined.split == list(first.split) + list(second.split)).all()
    for p in range(len(second)):
        assert (combined.path(len(first) + p) == second.path(p)).all()
    assert source["path"] == f"{a}, {b}"
    assert read_training_data([b, a])[1]["sha256"] != source["sha256"]  # the order is part of the data
    alone = motion_set(first, 0.2)
    assert len(motion_set(combined, 0.2).offsets) == len(alone.offsets) + len(motion_set(second, 0.2).offsets) - 1


def test_a_run_on_several_files_resumes_only_on_the_same_files(two, tmp_path):
    a, b = two
    config = TrainConfig(epochs=1, batch_size=4, device="cpu", threads=1)
    train([a, b], tmp_path / "run", TINY, config)
    train([a, b], tmp_path / "run", TINY, TrainConfig(**{**config.to_dict(), "epochs": 2}), resume=True)
    with pytest.raises(SettingsMismatchError, match="another dataset"):
        train([b, a], tmp_path / "run", TINY, TrainConfig(**{**config.to_dict(), "epochs": 3}), resume=True)


def test_clashing_files_are_refused(two, tmp_path):
    a, _ = two
    with pytest.raises(InputError, match="same file twice"):
        read_training_data([a, a])
    again = make_dataset(tmp_path, per=6, seed=1, names=("ws01",))
    with pytest.raises(InputError, match="also in an earlier --data file"):
        read_training_data([a, again])


def test_two_runs_in_one_scene_train_together_renumbered(two, tmp_path):
    a, _ = two
    other = make_dataset(tmp_path, per=4, seed=7, names=("ws01",))  # other queries in the same scene, numbered from 0
    combined, _ = read_training_data([a, other])
    first, second = read_dataset(a), read_dataset(other)
    assert len(combined) == len(first) + len(second)
    assert sorted(combined.index.tolist()) == list(range(len(first) + len(second)))
    later = combined.index >= len(first)
    assert (combined.split[later] == second.split).all()
    for p in range(len(second)):
        assert (combined.path(len(first) + p) == second.path(p)).all()
        assert (combined.start[len(first) + p] == second.start[p]).all()
