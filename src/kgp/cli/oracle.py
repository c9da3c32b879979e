"""``kgp oracle``: plan the imitation dataset with OMPL's RRT*; ``kgp oracle info`` summarises one."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from kgp.cli._common import Backend, Jobs, MotionCheck, Queries, Seed, console, err_console
from kgp.cli._tables import Rows, key_values, print_rows

#: Default budget per problem [s] of a fixed-budget run (``--converge off``, or a planner that is not anytime);
#: docs/oracle.md ("Choosing --time") has the measurement behind it.
DEFAULT_TIME_S = 1.0
#: Default convergence stop of an anytime planner (REL:WINDOW) and the budget [s] that bounds it; docs/oracle.md
#: ("Stopping at convergence"): the 12 x 800 run in about 19 minutes on 2 cores instead of 88, paths 1-2% longer.
DEFAULT_CONVERGE = "0.01:0.1"
DEFAULT_CONVERGE_TIME_S = 0.5

app = typer.Typer(
    rich_markup_mode=None,
    help="Plan oracle paths (RRT* by default) for seeded start/goal problems into an HDF5 dataset.",
    invoke_without_command=True,
)


@app.callback(invoke_without_command=True)
def oracle(
    ctx: typer.Context,
    workspaces: Annotated[
        list[str],
        typer.Option(
            "--workspaces",
            "--workspace",
            help="N (the first N training workspaces; past 12, seeded disassembly layouts), workspace YAML files or folders of them (every *.yaml, in name order); comma-separated or repeated.",
        ),
    ] = ["12"],  # noqa: B006 - typer reads the default, never mutates it
    per: Annotated[int, typer.Option("--per", min=0, help="Problems per workspace.")] = 800,
    out: Annotated[Path, typer.Option("--out", help="HDF5 dataset to write or resume.")] = Path("data/oracle.h5"),
    planner: Annotated[str, typer.Option("--planner", help="rrtstar, rrt, rrtconnect, bfmt, bitstar or informed-rrtstar.")] = "rrtstar",
    time_limit: Annotated[
        float | None,
        typer.Option(
            "--time",
            min=0.001,
            help=f"Planning time per problem [s]; the upper bound with --converge. Default: {DEFAULT_CONVERGE_TIME_S:g} with "
            f"a convergence stop, {DEFAULT_TIME_S:g} without.",
        ),
    ] = None,
    converge: Annotated[
        str | None,
        typer.Option(
            "--converge",
            help=f"REL:WINDOW: stop an anytime planner once its best cost fell by at most REL (a fraction) in the last "
            f"WINDOW seconds, --time the upper bound; 'off': always the whole --time (the behaviour before the option). "
            f"Default: {DEFAULT_CONVERGE} for rrtstar, bitstar and informed-rrtstar, off for the others.",
        ),
    ] = None,
    no_simplify: Annotated[bool, typer.Option("--no-simplify", help="Skip OMPL's path simplification.")] = False,
    allow_trivial: Annotated[bool, typer.Option("--allow-trivial", help="Keep pairs whose straight motion is already valid.")] = False,
    jobs: Jobs = 0,
    ray: Annotated[str | None, typer.Option("--ray", help="Run as Ray tasks on this cluster: 'auto' or HOST:PORT (pip install 'kgp\\[ray]').")] = None,
    motion_csv: Annotated[
        Path | None,
        typer.Option(
            "--motion",
            "--human",
            help="Worker's motion CSV (kgp human new): each problem sees the arm at a seeded time of it, as an obstacle "
                 "(--human: its old name, kept).",
        ),
    ] = None,
    seed: Seed = 0,
    backend: Backend = "fast",
    motion_check: MotionCheck = "sampled",
    queries: Queries = "uniform",
) -> None:
    """Plan PER problems in each workspace into OUT; rerunning the same command resumes it."""
    if ctx.invoked_subcommand is not None:
        return
    from kgp.collision import check_motion_check
    from kgp.contract.convergence import parse_convergence
    from kgp.contract.ompl import get_planner
    from kgp.errors import InputError
    from kgp.oracle.dataset import OracleSettings
    from kgp.oracle.run import resolve_workspaces, run_oracle

    spec = get_planner(planner)
    if converge is None:
        converge = DEFAULT_CONVERGE if spec.anytime else "off"
    if time_limit is None:
        time_limit = DEFAULT_TIME_S if parse_convergence(converge) is None else DEFAULT_CONVERGE_TIME_S
    motion = None
    if motion_csv is not None:
        from kgp.human import read_motion_csv
        from kgp.oracle.human import OracleMotion

        motion = OracleMotion(read_motion_csv(motion_csv), source=motion_csv.as_posix())
    motion_check = check_motion_check(motion_check, backend)
    parse_convergence(converge)  # a bad rule is refused before any workspace is read, as the settings would
    chosen = resolve_workspaces(workspaces)
    robots = sorted({w.robot for w in chosen})
    if len(robots) > 1:
        raise InputError(f"the workspaces are for robots {', '.join(robots)}; one dataset holds one robot's problems")
    settings = OracleSettings(
        planner=planner, time_limit_s=float(time_limit), simplify=not no_simplify, seed=seed, allow_trivial=allow_trivial,
        backend=backend, motion_check=motion_check, converge=converge, queries=queries, robot=robots[0],
    )
    counts = {"solved": 0, "failed": 0}
    # The bar starts once the file is opened and its settings checked, so an error stays one line.
    progress = _progress()
    bar = progress.add_task("oracle", total=None, solved=0, failed=0, rate="")
    started = time.perf_counter()

    def on_start(done: int, total: int) -> None:
        progress.update(bar, total=total, completed=done)
        progress.start()

    def on_result(outcome) -> None:
        counts["solved" if outcome.record.status == "solved" else "failed"] += 1
        planned = counts["solved"] + counts["failed"]
        rate = planned / max(time.perf_counter() - started, 1e-9)
        progress.update(bar, advance=1, solved=counts["solved"], failed=counts["failed"], rate=f"{rate:.2f} problems/s")

    try:
        summary = run_oracle(out, chosen, per, settings, jobs=jobs, ray_address=ray, on_start=on_start, on_result=on_result, motion=motion)
    except KeyboardInterrupt:
        progress.stop()
        err_console.print(f"kgp: interrupted; every finished problem is saved in {out}: rerun the same command to resume", soft_wrap=True)
        raise typer.Exit(130) from None
    finally:
        if progress.live.is_started:  # stopping a bar that never started prints an empty line before the error
            progress.stop()

    print_rows(_summary_table(summary, out))


def _progress() -> Progress:
    """The run's progress bar (on stderr: stdout stays for the summary)."""
    columns = (
        TextColumn("[bold]oracle[/]"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("[green]{task.fields[solved]} solved[/] [red]{task.fields[failed]} failed[/]"),
        TextColumn("{task.fields[rate]}"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
    )
    return Progress(*columns, console=err_console, transient=False)


def _summary_table(summary, out: Path) -> Rows:
    """What the run did (a :class:`kgp.oracle.run.RunSummary`), as a table."""
    table = key_values(f"oracle -> {out}", ("", "value"))
    table.add_row("problems in file", str(summary.total))
    table.add_row("planned now", str(summary.planned))
    table.add_row("solved in file", f"{summary.solved} ({summary.solved / max(summary.total, 1):.1%})")
    if summary.planned:
        table.add_row("wall time", f"{summary.wall_s:.1f} s")
        table.add_row("throughput", f"{summary.planned / summary.wall_s:.2f} problems/s")
        table.add_row("parallel efficiency", f"{summary.parallel_efficiency:.1%} of {summary.workers} workers")
    return table


def _stats(values: np.ndarray, unit: str) -> str:
    values = values[np.isfinite(values)]
    if not len(values):
        return "-"
    return f"{values.mean():.3f} ± {values.std():.3f} {unit} (median {np.median(values):.3f})"


@app.command("info")
def info(path: Annotated[Path, typer.Argument(help="An oracle HDF5 dataset.")]) -> None:
    """Counts per workspace and split, success rate, cost and time statistics."""
    from kgp.oracle.dataset import read_dataset
    from kgp.oracle.dataset.reader import round_entries
    from kgp.oracle.journal import journal_path, read_journal

    data = read_dataset(path)
    s = data.settings
    console.print(
        f"{path}: {data.attrs.get('format')}, planner {s.planner}, {s.time_limit_s:g} s, "
        f"{'fixed budget (converge off)' if s.convergence is None else f'converge {s.converge}'}, "
        f"simplify {'on' if s.simplify else 'off'}, seed {s.seed}, resolution {s.resolution_rad:g} rad, backend {s.backend}, "
        f"{'trivial pairs kept' if s.allow_trivial else 'trivial pairs rejected'}, queries {s.queries}, created {data.attrs.get('created_utc')}"
    )
    table = Rows("problems", ("workspace", "train", "test", "solved", "success", "cost ee \\[m]", "time \\[s]"))
    names = list(data.workspaces) + ["all"]
    for name in names:
        mask = np.ones(len(data), dtype=bool) if name == "all" else data.workspace == name
        solved = mask & data.solved
        count = int(mask.sum())
        table.add_row(
            name,
            f"{int((solved & (data.split == 'train')).sum())}/{int((mask & (data.split == 'train')).sum())}",
            f"{int((solved & (data.split == 'test')).sum())}/{int((mask & (data.split == 'test')).sum())}",
            str(int(solved.sum())),
            f"{solved.sum() / count:.1%}" if count else "-",
            f"{np.nanmean(data.cost_ee_m[solved]):.3f}" if solved.any() else "-",
            f"{np.mean(data.planning_time_s[mask]):.2f}" if count else "-",
        )
    print_rows(table)
    if data.motion is not None or data.human is not None:
        where = data.motion.describe() if data.motion is not None else "no stored motion"
        line = f"human: arm poses for {len(data)} problems from {where}"
        if data.human_time_s is not None and len(data):
            line += f", times {np.min(data.human_time_s):.2f}-{np.max(data.human_time_s):.2f} s"
        console.print(line)
    else:
        console.print("human: none (static workspaces)")
    statuses = {str(k): int(v) for k, v in zip(*np.unique(data.status, return_counts=True))}
    console.print("status: " + (", ".join(f"{k} {v}" for k, v in sorted(statuses.items())) or "none"))
    console.print(f"cost ee: {_stats(data.cost_ee_m[data.solved], 'm')}")
    console.print(f"cost joint: {_stats(data.cost_joint_rad[data.solved], 'rad')}")
    console.print(f"planning time: {_stats(data.planning_time_s, 's')}")
    console.print(f"waypoints: {len(data.waypoints)} stored")
    for entry in round_entries(data, str(path)):
        if entry.get("complete"):
            console.print(f"round {entry['round']}: complete ({entry.get('planner', '?')} rolled out, "
                          f"{entry.get('labelled', '?')} states labelled, {entry.get('labels_solved', '?')} solved)")
        else:
            console.print(f"[yellow]round {entry['round']}: unfinished (kgp aggregate was stopped); "
                          "rerun the same kgp aggregate command to finish it[/]")
    _, pending = read_journal(journal_path(path))
    if pending:
        console.print(f"[yellow]{len(pending)} more problem(s) wait in {journal_path(path)}: the run is unfinished; rerun it to resume[/]")
