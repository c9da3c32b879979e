"""``kgp train``: train the graph motion generator on an oracle dataset."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Annotated

import typer

from kgp.cli._common import Seed, console, err_console
from kgp.learning.archs import ARCHS, DEFAULT_ARCH


def train(
    data: Annotated[list[Path], typer.Option("--data", help="Oracle dataset (kgp-oracle/1 HDF5); repeat it to train on several static datasets as one.")] = [Path("data/oracle-800.h5")],  # noqa: B006 - typer reads the default
    out: Annotated[Path, typer.Option("--out", help="Run folder: last.pt, best.pt, train_log.csv, loss.png.")] = Path("runs/default"),
    epochs: Annotated[int, typer.Option("--epochs", min=1, help="Total epochs (a resumed run continues up to this).")] = 30,
    batch_size: Annotated[int, typer.Option("--batch-size", min=1, help="Motions per batch.")] = 32,
    lr: Annotated[float, typer.Option("--lr", min=0.0, help="Adam learning rate.")] = 1e-3,
    arch: Annotated[str, typer.Option("--arch", help=f"Network variant: {', '.join(ARCHS)}.")] = DEFAULT_ARCH,
    hidden: Annotated[int, typer.Option("--hidden", min=1, help="Width of the graph-convolution layers.")] = 64,
    layers: Annotated[int, typer.Option("--layers", min=1, help="Number of graph-convolution layers.")] = 3,
    step: Annotated[float, typer.Option("--step", min=0.0, help="Largest joint-space step [rad] between targets.")] = 0.3,
    device: Annotated[str, typer.Option("--device", help="auto, cpu or cuda.")] = "auto",
    threads: Annotated[int, typer.Option("--threads", min=0, help="Torch CPU threads (0: torch's default).")] = 0,
    seed: Seed = 0,
    reverse: Annotated[bool, typer.Option("--reverse/--no-reverse", help="Also learn each training motion backwards (goal to start).")] = True,
    subgoals: Annotated[int, typer.Option("--subgoals", min=0, max=100, help="Also learn this many prefixes of each training motion, each ending at a random intermediate state (its goal).")] = 0,
    noise: Annotated[float, typer.Option("--noise", min=0.0, max=1.0, help="Std [rad] of Gaussian noise on the training input states (0: off).")] = 0.0,
    schedule: Annotated[str, typer.Option("--schedule", help="Learning-rate schedule: constant or cosine (to 0 by the last epoch).")] = "constant",
    clearance: Annotated[float, typer.Option("--clearance", min=0.0, max=1e6, help="Weight of the clearance penalty on predicted configurations (0: the paper's loss alone).")] = 0.0,
    clearance_margin: Annotated[float, typer.Option("--clearance-margin", min=0.0, max=0.2, help="Clearance [m] below which the penalty starts.")] = 0.02,
    clearance_relative: Annotated[bool, typer.Option("--clearance-relative/--clearance-absolute", help="Penalise only what a prediction's clearance penalty adds over its own target's (labels that pass a board closely cost nothing where followed); absolute: the penalty itself.")] = False,
    self_clearance: Annotated[float, typer.Option("--self-clearance", min=0.0, max=1e6, help="Weight of the self-collision penalty on predicted configurations (0: off).")] = 0.0,
    resampling: Annotated[str, typer.Option("--resampling", help="Targets from an oracle path: arc (equal arc length, cuts corners) or vertices (each segment on its own, the path's vertices kept).")] = "arc",
    resume: Annotated[bool, typer.Option("--resume", help="Continue the run in --out from its last.pt.")] = False,
    force: Annotated[bool, typer.Option("--force", help="Start afresh even if --out holds a run.")] = False,
    init: Annotated[Path | None, typer.Option("--init", help="Start from this checkpoint's network (fine-tuning; --arch, --hidden, --layers, --step are then its own).")] = None,
) -> None:
    """Train KG-Planner's motion generator; writes checkpoints every epoch."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from kgp.errors import InputError
    from kgp.files.atomic import output_lock
    from kgp.model import ModelConfig
    from kgp.train import TrainConfig
    from kgp.train import train as run_training

    if arch not in ARCHS:
        raise InputError(f"--arch {arch!r} is not known; allowed: {', '.join(ARCHS)}")
    if not step > 0:
        raise InputError(f"--step must be a positive number of radians, got {step}")
    model_config = ModelConfig(arch=arch, hidden=hidden, layers=layers, step=step)
    config = TrainConfig(epochs=epochs, batch_size=batch_size, lr=lr, seed=seed, device=device, threads=threads, reverse=reverse,
                         subgoals=subgoals, noise=noise, schedule=schedule,
                         clearance=clearance, clearance_margin=clearance_margin,
                         self_clearance=self_clearance, resampling=resampling, clearance_relative=clearance_relative)
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} batches"),
        TextColumn("loss {task.fields[loss]:.4g}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    )
    # The lock also proves --out writable (not a file, not read-only) before the first epoch.
    bar = Progress(*columns, console=err_console, transient=False)
    tasks: dict[str, int] = {}

    def progress(phase: str, done: int, total: int, loss: float) -> None:
        if phase not in tasks:
            if not bar.live.is_started:  # from the first batch on: an error before it stays one line
                bar.start()
            tasks[phase] = bar.add_task(phase, total=total, loss=float("nan"))
        bar.update(tasks[phase], completed=done, loss=loss)

    command = " ".join(["kgp", *(shlex.quote(a) for a in sys.argv[1:])])
    try:
        with output_lock(out, folder=True):
            result = run_training(data[0] if len(data) == 1 else data, out, model_config, config, resume=resume, force=force, progress=progress, command=command,
                                  init=init)
    finally:
        if bar.live.is_started:
            bar.stop()
    if result.history:
        last = result.history[-1]
        console.print(
            f"{out}: epoch {last.epoch}, train loss {last.train_loss:.4g}, validation loss {last.val_loss:.4g} "
            f"(best {result.best_val_loss:.4g}), {result.motions_per_s:.0f} motions/s"
        )
