"""``kgp aggregate``: one DAgger round, dataset + model in, augmented dataset out (:mod:`kgp.dagger`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from kgp.cli._common import Backend, Jobs, Seed, err_console
from kgp.cli._tables import key_values, print_rows
from kgp.planner.catalog import help_list
from kgp.planner.models import DEFAULT_MODEL, SHIPPED_MODELS


def aggregate(
    data: Annotated[Path, typer.Option("--data", help="Oracle dataset (kgp-oracle/1), or an earlier round's output.")] = Path("data/oracle-800.h5"),
    model: Annotated[str, typer.Option("--model", help=f"Model checkpoint, or a shipped model's name ({', '.join(SHIPPED_MODELS)}).")] = DEFAULT_MODEL,
    out: Annotated[Path, typer.Option("--out", help="Augmented dataset to write or resume.")] = Path("data/aggregate.h5"),
    planner: Annotated[str, typer.Option("--planner", help=f"Neural planner to roll out: {help_list(needs_model=True)}.")] = "kg-b",
    problems: Annotated[int, typer.Option("--problems", min=1, help="Train-split problems to roll out (a seeded choice).")] = 800,
    states: Annotated[int, typer.Option("--states", min=1, max=100, help="Most visited states labelled per rollout.")] = 3,
    label: Annotated[str, typer.Option("--label", help="Oracle of the labels: rrtconnect (with simplification) or rrtstar.")] = "rrtconnect",
    time_limit: Annotated[float, typer.Option("--time", min=0.001, help="Label planning time per state [s].")] = 1.0,
    rollout_time: Annotated[float, typer.Option("--rollout-time", min=0.001, help="Planner time limit per rollout [s]; generous, so the step budget ends rollouts and a resume finds the same states.")] = 10.0,
    jobs: Jobs = 1,
    seed: Seed = 0,
    backend: Backend = "fast",
) -> None:
    """Roll the planner out on training problems, label the states it needed repair in with oracle paths, write DATA + labels to OUT; rerunning the same command resumes it."""
    from kgp.dagger import aggregate as run_round

    columns = (
        TextColumn("[bold]aggregate[/]"), BarColumn(), MofNCompleteColumn(),
        TextColumn("[green]{task.fields[solved]} rollouts solved[/], {task.fields[states]} states, {task.fields[labels]} labelled"),
        TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
    )
    progress = Progress(*columns, console=err_console, transient=False)
    bar = progress.add_task("aggregate", total=None, solved=0, states=0, labels=0)
    counts = {"solved": 0, "states": 0, "labels": 0}

    def on_start(total: int, saved: int) -> None:
        progress.update(bar, total=total)
        progress.start()

    def on_result(status: str, chosen: int, solved: int) -> None:
        counts["solved"] += status == "solved"
        counts["states"] += chosen
        counts["labels"] += solved
        progress.update(bar, advance=1, **counts)

    try:
        summary = run_round(data, model, out, planner=planner, problems=problems, states=states, label=label,
                            time_limit_s=time_limit, rollout_time_s=rollout_time, seed=seed, backend=backend, jobs=jobs,
                            on_start=on_start, on_result=on_result)
    except KeyboardInterrupt:
        progress.stop()
        err_console.print(f"kgp: interrupted; every finished label is saved in {out}: rerun the same command to resume", soft_wrap=True)
        raise typer.Exit(130) from None
    finally:
        if progress.live.is_started:
            progress.stop()
    table = key_values(f"round {summary.round}: {data} -> {out}", ("", "value"))
    table.add_row("rollouts", str(summary.rollouts))
    table.add_row(f"solved by {planner}", f"{summary.rollouts_solved} ({summary.rollouts_solved / max(summary.rollouts, 1):.1%})")
    table.add_row("repaired steps per rollout", f"{summary.repair_rounds_mean:.2f}")
    table.add_row("rollouts with states to label", str(summary.rollouts_labelled))
    table.add_row("states labelled", str(summary.labelled))
    table.add_row(f"labels solved ({label})", f"{summary.labels_solved} ({summary.labels_solved / max(summary.labelled, 1):.1%})")
    table.add_row("labelled by this run", str(summary.labelled_now))
    table.add_row("problems in file", str(summary.total))
    table.add_row("wall time", f"{summary.wall_s:.1f} s")
    print_rows(table)
