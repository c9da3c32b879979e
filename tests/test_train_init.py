"""``kgp train --init``: a run that starts from another checkpoint's network (fine-tuning after a DAgger round)."""

from __future__ import annotations

import pytest
import torch

from kgp.errors import InputError
from kgp.model import ModelConfig, load_checkpoint, sha256_file
from kgp.train import LAST, TrainConfig, train
from learning_data import make_dataset

TINY = ModelConfig(arch="residual", hidden=8, layers=2, step=0.2, robot="ur5e")


def test_init_starts_from_the_checkpoint_and_records_it(tmp_path):
    data = make_dataset(tmp_path, per=6, seed=4)
    config = TrainConfig(epochs=1, batch_size=4, device="cpu", threads=1, seed=3)
    train(data, tmp_path / "first", TINY, config)
    first = load_checkpoint(tmp_path / "first" / LAST, "ur5e")
    # a learning rate too small to move float32 weights: the run's network is the init's, exactly
    frozen = TrainConfig(**{**config.to_dict(), "lr": 1e-30, "seed": 9})
    train(data, tmp_path / "tuned", ModelConfig(arch="residual", hidden=32, layers=3, robot="ur5e"), frozen, init=tmp_path / "first" / LAST)
    tuned = load_checkpoint(tmp_path / "tuned" / LAST, "ur5e")
    assert tuned["config"] == first["config"]  # width, depth and feature statistics are the init's
    for key, value in first["state_dict"].items():
        assert torch.equal(tuned["state_dict"][key], value), key
    assert tuned["init"] == {"path": str(tmp_path / "first" / LAST), "sha256": sha256_file(tmp_path / "first" / LAST)}
    # a resumed run keeps that record; --init with --resume is refused in one line
    train(data, tmp_path / "tuned", TINY, TrainConfig(**{**frozen.to_dict(), "epochs": 2}), resume=True)
    assert load_checkpoint(tmp_path / "tuned" / LAST, "ur5e")["init"] == tuned["init"]
    with pytest.raises(InputError, match="--init starts a run from another checkpoint"):
        train(data, tmp_path / "tuned", TINY, frozen, resume=True, init=tmp_path / "first" / LAST)
    assert first.get("init") is None
