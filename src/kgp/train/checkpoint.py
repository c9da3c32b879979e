"""Where a run starts (afresh, its own ``last.pt``, or another run's checkpoint) and what every epoch saves.

A resumed run restores the model, the optimizer and both random streams, so it ends bit
for bit where an uninterrupted run would. Every epoch writes ``last.pt`` (and ``best.pt``
on a validation improvement) atomically; the keys are :data:`kgp.files.formats.CHECKPOINT_KEYS`.
"""

from __future__ import annotations

import logging
import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from kgp.errors import InputError, SettingsMismatchError
from kgp.learning.graph import FEATURES
from kgp.model import KGNet, ModelConfig, load_checkpoint, save_checkpoint, sha256_file
from kgp.train.config import RESUME_KEYS, TrainConfig
from kgp.train.runlog import BEST, LAST, LOG_CSV, LOSS_PNG, EpochRecord

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Start:
    """What a run starts from.

    Attributes:
        model_config: the network to build: the caller's, or the checkpoint's on resume or init.
        resumed: the run's own ``last.pt`` (a loaded checkpoint dict) when resuming, else None.
        init: the ``--init`` checkpoint dict (fine-tuning), else None.
        origin: ``{"path", "sha256"}`` of the checkpoint the run's first epoch started from, or
            None; stored in every checkpoint as ``init`` (a resumed run keeps its first part's).
    """

    model_config: ModelConfig
    resumed: dict[str, Any] | None = None
    init: dict[str, Any] | None = None
    origin: dict[str, str] | None = None


def starting_point(run_dir: Path, model_config: ModelConfig, config: TrainConfig, robot: str, digest: str,
                   resume: bool, force: bool, init: str | Path | None) -> Start:
    """Check what ``run_dir`` holds against the request and load what the run starts from.

    Raises:
        InputError: ``--init`` with ``--resume``, or a run in ``run_dir`` without ``--resume``/``--force``.
        FormatError: a bad checkpoint. SettingsMismatchError: resuming with other settings or data.
    """
    start_from = None
    if init is not None:
        if resume:
            raise InputError("--init starts a run from another checkpoint; --resume continues this run's own: pass one")
        start_from = _widened(load_checkpoint(init, robot=robot), model_config)
        model_config = ModelConfig.from_dict({"robot": start_from["robot"], **start_from["config"]})
    held = [name for name in (LAST, BEST, LOG_CSV, LOSS_PNG) if (run_dir / name).exists()]
    if not resume and not force and held:  # best.pt or a log without last.pt is still someone's run
        raise InputError(f"{run_dir / held[0]} exists; pass --resume to continue that run or --force to start afresh")
    if not resume:
        origin = {"path": str(init), "sha256": sha256_file(init)} if init is not None else None
        return Start(model_config, init=start_from, origin=origin)
    checkpoint = load_checkpoint(run_dir / LAST, robot=robot)
    if checkpoint["dataset"]["sha256"] != digest:
        raise SettingsMismatchError(
            f"{run_dir / LAST} was trained on another dataset ({checkpoint['dataset']['path']}); resume with that file"
        )
    saved = TrainConfig(**checkpoint["training"])
    for key in RESUME_KEYS:
        if getattr(saved, key) != getattr(config, key):
            raise SettingsMismatchError(
                f"{run_dir / LAST} was trained with {key} {getattr(saved, key)!r}, not {getattr(config, key)!r}; "
                "resume with the run's settings (only --epochs and --device may change)"
            )
    return Start(ModelConfig.from_dict({"robot": checkpoint["robot"], **checkpoint["config"]}), resumed=checkpoint, origin=checkpoint.get("init"))


def _widened(checkpoint: dict[str, Any], requested: ModelConfig) -> dict[str, Any]:
    """``checkpoint`` as a ``rich-near`` network where ``requested`` is the near variant of its arch (the same arch
    but for the features): the first layer's weights on the near channels start at zero, so the network starts as
    the checkpoint's and training teaches it the new channels; any other checkpoint unchanged (its arch rules)."""
    config = ModelConfig.from_dict(checkpoint["config"])
    if requested.spec.features != "rich-near" or config.spec.features != "rich" or \
            replace(requested.spec, features="rich", description="") != replace(config.spec, features="rich", description=""):
        return checkpoint
    state = dict(checkpoint["state_dict"])
    first = state["convs.0.weight"]
    extra = FEATURES["rich-near"] - first.shape[1]
    state["convs.0.weight"] = torch.cat([first, first.new_zeros(first.shape[0], extra)], dim=1)
    log.info("widening the --init network to %s: its first layer's weights on the near channels start at 0", requested.arch)
    return {**checkpoint, "state_dict": state, "config": {**checkpoint["config"], "arch": requested.arch}}


def restore(start: Start, model: KGNet, optimizer: torch.optim.Optimizer, rng: np.random.Generator,
            run_dir: Path) -> tuple[list[EpochRecord], float, int]:
    """Load ``start``'s weights (and, resuming, optimizer, random streams and log) into the run;
    returns (the epochs so far, the best validation objective so far, the next epoch)."""
    checkpoint = start.resumed
    if checkpoint is None:
        if start.init is not None:
            model.load_state_dict(start.init["state_dict"])  # a checkpoint of another shape fails here, not mid-epoch
            log.info("starting %s from %s", run_dir, start.origin["path"])
        return [], math.inf, 1
    model.load_state_dict(checkpoint["state_dict"])
    optimizer.load_state_dict(checkpoint["optimizer"])
    torch.set_rng_state(checkpoint["rng"]["torch"])
    _restore_numpy(rng, checkpoint["rng"]["numpy"])
    first_epoch = int(checkpoint["epoch"]) + 1
    log.info("resuming %s at epoch %d", run_dir, first_epoch)
    return [EpochRecord(**row) for row in checkpoint["history"]], float(checkpoint["best_val_loss"]), first_epoch


@dataclass(frozen=True)
class Provenance:
    """What every checkpoint of a run records about how it was made.

    Attributes:
        dataset: ``{"path", "sha256"}`` of the oracle dataset.
        training: :meth:`TrainConfig.to_dict`.
        command: the command line that started the run ("" from the library).
        init: :attr:`Start.origin`.
    """

    dataset: dict[str, str]
    training: dict[str, Any]
    command: str
    init: dict[str, str] | None


def save_epoch(run_dir: Path, model: KGNet, optimizer: torch.optim.Optimizer, rng: np.random.Generator,
               history: list[EpochRecord], best: float, improved: bool, provenance: Provenance) -> None:
    """``last.pt`` after the last epoch of ``history``, and ``best.pt`` too when it ``improved``."""
    last = history[-1]
    fields = dict(
        optimizer=optimizer.state_dict(),
        epoch=last.epoch,
        train_loss=last.train_loss,
        val_loss=last.val_loss,
        best_val_loss=best,
        history=[asdict(r) for r in history],
        dataset=provenance.dataset,
        training=provenance.training,
        rng={"torch": torch.get_rng_state(), "numpy": _numpy_state(rng)},
        command=provenance.command,
        init=provenance.init,
    )
    save_checkpoint(run_dir / LAST, model, **fields)
    if improved:
        save_checkpoint(run_dir / BEST, model, **fields)


def _numpy_state(rng: np.random.Generator) -> dict[str, Any]:
    """The generator state with its 128-bit integers as strings (weights_only-safe)."""
    state = rng.bit_generator.state
    return {
        "bit_generator": state["bit_generator"],
        "state": str(state["state"]["state"]),
        "inc": str(state["state"]["inc"]),
        "has_uint32": int(state["has_uint32"]),
        "uinteger": int(state["uinteger"]),
    }


def _restore_numpy(rng: np.random.Generator, saved: dict[str, Any]) -> None:
    rng.bit_generator.state = {
        "bit_generator": saved["bit_generator"],
        "state": {"state": int(saved["state"]), "inc": int(saved["inc"])},
        "has_uint32": int(saved["has_uint32"]),
        "uinteger": int(saved["uinteger"]),
    }
