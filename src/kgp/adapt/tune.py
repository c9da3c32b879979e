"""The training phase of an adaptation: fine-tune the base model on the cell's oracle data until the budget is spent.

It is :func:`kgp.train.train` with ``init`` (``kgp train --init``): the base model's network and
feature statistics, its own training settings (batch size, learning rate, clearance penalty,
reversed motions), a constant learning rate (the budget, not a fixed count, sets the epochs), and a
stop after the epoch past which the next one would not fit in the budget. An interrupted training
resumes from its ``last.pt``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import fields
from pathlib import Path
from typing import Any

from kgp.adapt.settings import MAX_EPOCHS, AdaptProgress, AdaptSettings
from kgp.adapt.work import AdaptState
from kgp.model import ModelConfig
from kgp.train import LAST, EpochRecord, TrainConfig, TrainResult, train

Report = Callable[[AdaptProgress], None]


def train_config(base: dict[str, Any], settings: AdaptSettings) -> TrainConfig:
    """The base model's own training settings (those this kgp knows), with the adaptation's epochs, seed and device."""
    known = {f.name for f in fields(TrainConfig)}
    saved = {key: value for key, value in (base.get("training") or {}).items() if key in known}
    return TrainConfig(**{**saved, "epochs": settings.epochs or MAX_EPOCHS, "schedule": "constant", "seed": settings.seed,
                          "device": settings.device, "threads": settings.threads})


def run_train_phase(data: Path, run_dir: Path, base_path: Path, base: dict[str, Any], state: AdaptState,
                    settings: AdaptSettings, work: Path, report: Report | None, command: str = "") -> TrainResult | None:
    """Fine-tune ``base`` (loaded from ``base_path``) on ``data`` in ``run_dir`` until the budget is spent.

    The training's budget is the whole budget less the oracle's seconds. At least one epoch runs, so a
    model is written even when the oracle used everything; a resumed run whose budget is already spent
    trains no more (returns None). ``state.train_s`` grows by the seconds spent (saved every epoch).
    """
    budget = settings.budget_s - state.oracle_s
    resume = (run_dir / LAST).exists()
    if resume and state.train_s >= budget:
        return None
    started, spent_before = time.perf_counter(), state.train_s

    def elapsed() -> float:
        return spent_before + time.perf_counter() - started

    def stop(record: EpochRecord) -> bool:
        state.train_s = elapsed()
        state.save(work)
        return state.train_s + record.seconds > budget  # the next epoch would end past the budget

    def progress(phase: str, done: int, total: int, loss: float) -> None:
        if report is not None:
            epoch = int(phase.split()[1].split("/")[0])  # "epoch N/M"
            report(AdaptProgress("train", elapsed(), budget, epoch - 1, settings.epochs, loss=loss, batch=done, batches=total))

    try:
        return train(data, run_dir, ModelConfig(), train_config(base, settings), resume=resume,
                     init=None if resume else base_path, progress=progress, command=command, stop=stop)
    finally:
        state.train_s = elapsed()
        state.save(work)
