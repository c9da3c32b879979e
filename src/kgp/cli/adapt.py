"""``kgp adapt``: specialise a model to one cell (oracle problems in it, then fine-tuning), within a time budget."""

from __future__ import annotations

import shlex
import sys
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from kgp.cli._common import Force, Jobs, Seed, err_console
from kgp.cli._tables import Rows, key_values, print_rows


def adapt(
    workspace: Annotated[Path, typer.Option("--workspace", "-w", help="The cell: a workspace YAML (e.g. from kgp workspace import).")],
    out: Annotated[Path, typer.Option("--out", help="The adapted model to write; its work folder OUT.adapt/ sits beside it.")],
    model: Annotated[str | None, typer.Option("--model", help="The model to start from: a checkpoint or a shipped model's name (default: the shipped default).")] = None,
    minutes: Annotated[float, typer.Option("--minutes", min=0.01, max=1440.0, help="Whole budget [min], oracle (60%) and training (the rest) together.")] = 15.0,
    problems: Annotated[int | None, typer.Option("--problems", min=1, max=100_000, help="Most oracle problems (default: as many as the oracle's share of the budget allows).")] = None,
    epochs: Annotated[int | None, typer.Option("--epochs", min=1, max=1_000, help="Most training epochs (default: as many as the budget allows).")] = None,
    queries: Annotated[str | None, typer.Option("--queries", help="The oracle's problems: uniform, task (stow start -> a pose in the cell's task regions, by IK) or mixed (every second one task-like); task and mixed need a cell with task regions. Default: uniform (docs/model.md).")] = None,
    jobs: Jobs = 0,
    seed: Seed = 0,
    device: Annotated[str, typer.Option("--device", help="Training device: auto, cpu or cuda.")] = "auto",
    force: Force = False,
) -> None:
    """Plan oracle problems in one cell, fine-tune the model on them, write OUT; rerunning the same command resumes it."""
    from kgp.adapt import AdaptSettings
    from kgp.adapt import adapt as run_adapt
    from kgp.errors import InputError

    if device not in ("auto", "cpu", "cuda"):
        raise InputError(f"--device must be auto, cpu or cuda, got {device!r}")
    settings = AdaptSettings(minutes=minutes, problems=problems, epochs=epochs, seed=seed, jobs=jobs, device=device, queries=queries)
    bar = _Bar(settings)
    command = " ".join(["kgp", *(shlex.quote(a) for a in sys.argv[1:])])
    try:
        result = run_adapt(workspace, out, settings, model=model, force=force, progress=bar.report, command=command)
    except KeyboardInterrupt:
        bar.stop()
        err_console.print(f"kgp: interrupted; the work so far is kept in {out}.adapt/: rerun the same command to resume", soft_wrap=True)
        raise typer.Exit(130) from None
    finally:
        bar.stop()
    print_rows(_summary(result))


class _Bar:
    """The adaptation's progress on stderr: one bar per phase, filled by time or by count, whichever is further."""

    def __init__(self, settings) -> None:
        columns = (
            TextColumn("[bold]{task.description:6}[/]"),
            BarColumn(),
            TextColumn("{task.fields[text]}"),
            TimeElapsedColumn(),
            TextColumn("ETA {task.fields[eta]}"),
        )
        self.settings = settings
        self.progress = Progress(*columns, console=err_console, transient=False)
        self.tasks: dict[str, int] = {}
        self.rate_since: dict[str, tuple[float, int]] = {}

    def report(self, event) -> None:
        if event.phase not in self.tasks:
            for other in self.tasks.values():  # the oracle is over: its bar shows what it reached
                self.progress.update(other, completed=100)
            if not self.progress.live.is_started:  # from the first report on: an error before it stays one line
                self.progress.start()
            self.tasks[event.phase] = self.progress.add_task(event.phase, total=100, text="", eta="")
            self.rate_since[event.phase] = (time.perf_counter(), event.done)
        fraction = event.elapsed_s / event.budget_s if event.budget_s > 0 else 1.0
        if event.total:
            fraction = max(fraction, (event.done + (event.batch / event.batches if event.batches else 0)) / event.total)
        left = max(0.0, (1.0 - min(fraction, 1.0)) * event.budget_s)
        if event.phase == "oracle":
            left += self.settings.budget_s - event.budget_s  # the training's part follows
            text = f"{event.done} problems, [green]{event.solved} solved[/]{self._rate(event)}"
        else:
            text = f"epoch {event.done + 1}, batch {event.batch}/{event.batches}, loss {event.loss:.4g}"
        self.progress.update(self.tasks[event.phase], completed=100 * min(fraction, 1.0), text=text, eta=_clock(left))

    def _rate(self, event) -> str:
        since, first = self.rate_since[event.phase]
        seconds = time.perf_counter() - since
        return f", {(event.done - first) / seconds:.2f} problems/s" if seconds > 1 else ""

    def stop(self) -> None:
        if self.progress.live.is_started:
            self.progress.stop()


def _clock(seconds: float) -> str:
    minutes, seconds = divmod(int(round(seconds)), 60)
    return f"{minutes}:{seconds:02d}"


def _summary(result) -> Rows:
    """What the adaptation did (a :class:`kgp.adapt.AdaptResult`), as a table."""
    table = key_values(f"adapt -> {result.out}" + (" (already done: nothing ran)" if result.already_done else ""), ("", "value"))
    table.add_row("oracle problems", f"{result.problems} ({result.solved} solved, {result.train_solved} for training)")
    table.add_row("oracle time", f"{result.oracle_s:.0f} s")
    table.add_row("training epochs", f"{result.epochs} (best {result.best_epoch}, validation {result.best_val_loss:.4g})")
    table.add_row("training time", f"{result.train_s:.0f} s")
    table.add_row("work folder", str(result.work))
    return table
