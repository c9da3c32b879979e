"""The run folder's log: one :class:`EpochRecord` per epoch, ``train_log.csv`` and ``loss.png``."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path

from kgp.files.atomic import atomic_path, atomic_write_text

#: File names inside a run folder.
LAST, BEST, LOG_CSV, LOSS_PNG = "last.pt", "best.pt", "train_log.csv", "loss.png"
LOG_COLUMNS = ("epoch", "train_loss", "val_loss", "val_step_error_rad", "motions", "samples", "seconds", "lr",
               "val_clearance_m2", "val_objective")


@dataclass(frozen=True)
class EpochRecord:
    """One row of train_log.csv."""

    epoch: int
    train_loss: float
    val_loss: float
    val_step_error_rad: float
    motions: int
    samples: int
    seconds: float
    lr: float
    val_clearance_m2: float = math.nan
    val_objective: float = math.nan


def write_log(run_dir: Path, history: list[EpochRecord]) -> None:
    """train_log.csv (rewritten whole, atomically) and loss.png."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(LOG_COLUMNS)
    for row in history:
        writer.writerow([getattr(row, c) if isinstance(getattr(row, c), int) else f"{getattr(row, c):.6g}" for c in LOG_COLUMNS])
    atomic_write_text(run_dir / LOG_CSV, buffer.getvalue())
    plot_losses(history, run_dir / LOSS_PNG)


def plot_losses(history: list[EpochRecord], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    figure = Figure(figsize=(6, 4), dpi=100)
    axes = figure.add_subplot()
    epochs = [r.epoch for r in history]
    axes.plot(epochs, [r.train_loss for r in history], marker="o", label="train")
    axes.plot(epochs, [r.val_loss for r in history], marker="o", label="validation")
    axes.set_xlabel("epoch")
    axes.xaxis.set_major_locator(MaxNLocator(integer=True))
    axes.set_ylabel("loss per motion [rad²]")
    axes.set_title("sum over a motion's steps of ||error||², mean over motions", fontsize=9)
    if all(r.train_loss > 0 and r.val_loss > 0 for r in history):
        axes.set_yscale("log")
    axes.grid(True, alpha=0.3)
    axes.legend()
    figure.tight_layout()
    with atomic_path(path) as tmp:
        figure.savefig(tmp, format="png")
