"""The training loop: :func:`train` a run folder from an oracle dataset, epoch by epoch."""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from kgp.errors import FormatError, InputError
from kgp.learning.graph import FeatureStats
from kgp.model import KGNet, ModelConfig
from kgp.train.checkpoint import Provenance, Start, restore, save_epoch, starting_point
from kgp.train.config import TrainConfig
from kgp.train.loss import MotionTensors, evaluate
from kgp.train.motions import MotionSet, motion_set, training_motions
from kgp.train.runlog import EpochRecord, write_log
from kgp.train.sources import DataPaths, read_training_data

log = logging.getLogger(__name__)

#: ``progress(phase, done, total, loss)``: called after every batch (phase ``"epoch N/M"``).
Progress = Callable[[str, int, int, float], None]
#: ``stop(record)``: called after every epoch's checkpoints; True ends the run there (``kgp adapt``'s budget).
Stop = Callable[[EpochRecord], bool]


@dataclass(frozen=True)
class TrainResult:
    """What a run produced.

    Attributes:
        run_dir: the run folder.
        history: every epoch so far (also those of a resumed run's earlier part).
        best_val_loss: the lowest validation objective (the paper's loss, plus the
            weighted clearance penalty when training with one).
        motions_per_s: throughput of this invocation's epochs: train motions per second of
            training and validation (checkpoint and plot writing excluded).
    """

    run_dir: Path
    history: tuple[EpochRecord, ...]
    best_val_loss: float
    motions_per_s: float


def resolve_device(name: str) -> torch.device:
    """The torch device of ``--device`` (``auto``: CUDA when torch sees one)."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise InputError("--device cuda was asked for, but torch sees no CUDA device; use --device cpu or auto")
    return torch.device(name)


def train(
    data_path: DataPaths,
    run_dir: str | os.PathLike,
    model_config: ModelConfig,
    config: TrainConfig = TrainConfig(),
    resume: bool = False,
    force: bool = False,
    progress: Progress | None = None,
    command: str = "",
    init: str | os.PathLike | None = None,
    stop: Stop | None = None,
) -> TrainResult:
    """Train (or resume) a run.

    Args:
        data_path: a ``kgp-oracle/1`` dataset, or several trained on as one (:mod:`kgp.train.sources`).
        run_dir: the run folder (created).
        model_config: the network; its feature statistics are replaced by the
            training motions' own and ``human_nodes`` by the dataset's (4 with
            ``/problems/human``, else 0). Ignored on resume (the checkpoint's is used).
        config: training settings. On resume only ``epochs`` and ``device`` may differ.
        resume: continue from ``run_dir/last.pt``.
        force: start afresh even if ``run_dir`` already holds a run.
        command: the command line that started the run, stored in every checkpoint.
        init: a checkpoint to start from (fine-tuning, e.g. after a DAgger round): its network
            (``ModelConfig``, feature statistics included, and weights) replaces ``model_config``;
            the optimizer, the epochs and the random streams start afresh. Stored in every
            checkpoint as ``init`` (path and sha256). Not with ``resume`` (the run's own last.pt).
        progress: called as ``progress(phase, done, total, loss)`` for every batch
            (phase ``"epoch N/M"``) so a CLI can draw a bar.
        stop: called with every epoch's record once its checkpoints are written; True ends the
            run after that epoch (a later ``resume`` continues it, up to ``config.epochs``).

    Raises:
        FormatError: bad dataset or checkpoint. SettingsMismatchError: resuming with
            other settings or another dataset.
    """
    run_dir = Path(run_dir)
    dataset, source = read_training_data(data_path)
    robot = dataset.settings.robot
    digest = source["sha256"]
    device = resolve_device(config.device)
    if config.threads:
        torch.set_num_threads(config.threads)
    start = starting_point(run_dir, model_config, config, robot, digest, resume, force, init)
    data = motion_set(dataset, start.model_config.step, reverse=config.reverse, subgoals=config.subgoals, seed=config.seed,
                      resampling=config.resampling)
    model_config = _network(start, data, robot, init)
    train_idx, val_idx = training_motions(data, config.val_fraction, config.seed, config.reverse)

    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    model = KGNet(model_config).to(device)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    history, best, first_epoch = restore(start, model, optimizer, rng, run_dir)
    provenance = Provenance(source, config.to_dict(), command, start.origin)
    tensors = MotionTensors(data, model, device)
    samples = int(len(data.samples(train_idx)))
    busy, trained_motions = 0.0, 0
    for epoch in range(first_epoch, config.epochs + 1):
        record = _epoch(epoch, tensors, optimizer, rng, train_idx, val_idx, samples, config, progress)
        busy += record.seconds
        trained_motions += record.motions
        history.append(record)
        improved = record.val_objective < best
        best = min(best, record.val_objective)
        save_epoch(run_dir, model, optimizer, rng, history, best, improved, provenance)
        write_log(run_dir, history)
        log.info("epoch %d/%d train %.5g val %.5g (%.1f s)", epoch, config.epochs, record.train_loss, record.val_loss,
                 record.seconds)
        if stop is not None and stop(record):
            break
    return TrainResult(run_dir, tuple(history), best, trained_motions / busy if busy > 0 else 0.0)


def _network(start: Start, data: MotionSet, robot: str, init) -> ModelConfig:
    """The network to train: a fresh run's takes the training motions' feature statistics and the
    dataset's human nodes; a resumed or fine-tuned one keeps its checkpoint's, which must fit the data."""
    model_config = start.model_config
    if start.init is not None and (data.human is not None) != (model_config.human_nodes > 0):
        raise InputError(f"--init {init} was trained {'with' if model_config.human_nodes else 'without'} the worker's arm, "
                         f"the dataset has {'arm poses' if data.human is not None else 'none'}: start from a model of the same kind")
    if start.resumed is None and start.init is None:
        stats = FeatureStats.from_corners(data.corners[data.box_mask])
        humans = 0 if data.human is None else int(data.human.shape[1])  # the worker's arm joints, if the data has them
        model_config = ModelConfig(
            **{**model_config.to_dict(), "obstacle_mean": stats.mean, "obstacle_std": stats.std, "robot": robot, "human_nodes": humans}
        )
    if model_config.robot != robot:
        raise FormatError(f"the model is for robot {model_config.robot!r}, the dataset for {robot!r}")
    return model_config


def _epoch(epoch: int, tensors: MotionTensors, optimizer: torch.optim.Optimizer, rng: np.random.Generator,
           train_idx: np.ndarray, val_idx: np.ndarray, samples: int, config: TrainConfig,
           progress: Progress | None) -> EpochRecord:
    """One epoch: the training motions shuffled by ``rng`` in batches, then validation."""
    tick = time.perf_counter()
    lr = config.lr_at(epoch)
    for group in optimizer.param_groups:
        group["lr"] = lr
    tensors.model.train()
    order = train_idx[rng.permutation(len(train_idx))]
    phase = f"epoch {epoch}/{config.epochs}"
    train_loss, seen = _fit(tensors, optimizer, order, config, phase, progress)
    val_loss, val_step, val_clear = evaluate(tensors, val_idx, margin=config.clearance_margin,
                                             relative=config.clearance_relative)
    objective = val_loss + config.clearance * val_clear if config.clearance > 0 else val_loss
    if not math.isfinite(objective):
        raise InputError(f"{phase}: the validation loss is not finite; the data or --lr is at fault "
                         f"(last.pt keeps the last finite epoch, if any)")
    return EpochRecord(epoch, train_loss, val_loss, val_step, seen, samples, time.perf_counter() - tick, lr,
                       val_clear, objective)


def _fit(tensors: MotionTensors, optimizer: torch.optim.Optimizer, order: np.ndarray, config: TrainConfig, phase: str,
         progress: Progress | None) -> tuple[float, int]:
    """Adam steps over ``order`` in batches of ``config.batch_size`` motions; (mean loss per motion, motions)."""
    total, seen = 0.0, 0
    n_batches = math.ceil(len(order) / config.batch_size)
    for b in range(n_batches):
        motions = order[b * config.batch_size : (b + 1) * config.batch_size]
        loss = tensors.squared_error(motions, noise=config.noise, clearance=config.clearance,
                                     margin=config.clearance_margin,
                                     self_clearance=config.self_clearance,
                                     relative=config.clearance_relative).sum() / len(motions)
        if not torch.isfinite(loss):  # stop before a NaN step ruins the weights and reaches a checkpoint
            raise InputError(f"{phase}, batch {b + 1}: the training loss is not finite; the data or --lr is at fault "
                             f"(last.pt keeps the last finite epoch, if any)")
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        total += float(loss.detach()) * len(motions)
        seen += len(motions)
        if progress is not None:
            progress(phase, b + 1, n_batches, total / seen)
    return total / max(seen, 1), seen
