"""``kgp bench``: the paper's comparison (Table, unseen-workspace table) in one command."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any

import typer
from typer.core import TyperCommand

from kgp.cli._common import Backend, Jobs, MotionCheck, Queries, Seed, console, err_console
from kgp.cli.simulate import BodySpeed, HandSpeed, PredictionOption, SensingLatency, SensingNoise, prediction_settings
from kgp.files.atomic import output_lock
from kgp.planner.catalog import help_list

#: Options that take several values after one flag (``--against rrt rrtstar bfmt``).
GREEDY = ("--planners", "--against", "--margins", "--workspace", "-w")


class BenchCommand(TyperCommand):
    """Lets the list options take space-separated values: ``--against rrt rrtstar`` = ``--against rrt --against rrtstar``."""

    def parse_args(self, ctx, args: list[str]) -> list[str]:
        expanded: list[str] = []
        current = None
        for token in args:
            if token.startswith("-") and not _number(token):
                current = token if token in GREEDY else None
                expanded.append(token)
            elif current is not None and expanded[-1] != current:
                expanded += [current, token]
            else:
                expanded.append(token)
        return super().parse_args(ctx, expanded)


def _number(token: str) -> bool:
    try:
        float(token)
        return True
    except ValueError:
        return False


def bench(
    data: Annotated[Path, typer.Option("--data", help="Oracle dataset whose test split is benchmarked.")] = Path("data/oracle-800.h5"),
    workspace: Annotated[list[Path] | None, typer.Option("--workspace", "-w", help="Fresh problems on these workspace YAML files instead of --data.")] = None,
    problems_dir: Annotated[Path | None, typer.Option("--problems", help="A folder of problem files (kgp-problem/1, *.yaml; workspace files there are skipped) instead of --data.")] = None,
    per: Annotated[int, typer.Option("--per", min=1, help="Fresh problems per --workspace.")] = 400,
    allow_trivial: Annotated[bool, typer.Option("--allow-trivial", help="With --workspace: keep pairs joined by a valid straight motion (uniform reachable pairs, the paper-comparable protocol).")] = False,
    queries: Queries = "uniform",
    limit: Annotated[int | None, typer.Option("--limit", min=0, help="Only the first N problems (spread over the workspaces).")] = None,
    planners: Annotated[list[str] | None, typer.Option("--planners", help=f"Planners that need a model (default: all of them: {help_list(needs_model=True)}; none: the baselines only); with --dynamic the rows (default: kg-b kg-hybrid never-replan rrtconnect-replan).")] = None,
    against: Annotated[list[str] | None, typer.Option("--against", help=f"Baselines: {help_list(needs_model=False)}; the anytime ones and bfmt get one row per --margins value (docs/bench.md, 'Planners').")] = None,
    margins: Annotated[list[float] | None, typer.Option("--margins", help="Cost margins of the anytime rows and BFMT* over kg-b's cost (0.1 = 10%).")] = None,
    max_time: Annotated[float, typer.Option("--time", "--max-time", min=0.001, help="Planning time limit of every row on every problem [s], as kgp plan's --time (--max-time: the former name, still taken).")] = 8.0,
    reference_time: Annotated[float, typer.Option("--reference-time", min=0.001, help="RRT* time [s] for the reference cost where kg-b and the oracle have none.")] = 8.0,
    model: Annotated[Path | None, typer.Option("--model", help="Model checkpoint (default: the shipped one).")] = None,
    out: Annotated[Path | None, typer.Option("--out", help="Output folder (default: bench, or bench-dynamic with --dynamic); rerunning the same static command resumes it.")] = None,
    split: Annotated[str, typer.Option("--split", help="Dataset split: test, train or all.")] = "test",
    resolution: Annotated[float | None, typer.Option("--resolution", min=1e-6, help="Motion-check resolution [rad] (default: the dataset's, else 0.01).")] = None,
    seed: Seed = 0,
    jobs: Jobs = 0,
    backend: Backend = "fast",
    motion_check: MotionCheck = "sampled",
    ray: Annotated[bool, typer.Option("--ray", help="Run the problems as Ray tasks (the optional extra).")] = False,
    ray_address: Annotated[str, typer.Option("--ray-address", help="Ray cluster address for --ray.")] = "auto",
    fresh: Annotated[bool, typer.Option("--fresh", help="Discard what --out holds and start over.")] = False,
    force: Annotated[bool, typer.Option("--force", help="Overwrite the reports in --out even though no journal there says this command made them.")] = False,
    dynamic: Annotated[bool, typer.Option("--dynamic", help="Execute plans among the worker's moving arm (--motion) with re-planning; rows kg-b kg-hybrid never-replan rrtconnect-replan.")] = False,
    motion_csv: Annotated[Path | None, typer.Option("--motion", "--human", help="--dynamic: motion CSV of the worker's arm (default: the workspace's human.motion; --human: its old name, kept).")] = None,
    episodes: Annotated[int, typer.Option("--episodes", min=1, help="--dynamic: seeded episodes (start, goal, start time in the motion).")] = 100,
    rate: Annotated[float, typer.Option("--rate", min=1.0, max=1000.0, help="--dynamic: control rate [Hz].")] = 30.0,
    speed: Annotated[float, typer.Option("--speed", min=0.001, max=10.0, help="--dynamic: largest joint speed [rad/s].")] = 1.0,
    lookahead: Annotated[float | None, typer.Option("--lookahead", min=0.0, max=10.0, help="--dynamic: look-ahead of the collision check [s] (default 0.5; with --timed 1.0).")] = None,
    episode_time: Annotated[float, typer.Option("--episode-time", "--time-limit", min=0.001, max=3600.0, help="--dynamic: simulated time to reach the goal [s] (--time-limit: its old name, kept).")] = 30.0,
    replan_time: Annotated[float | None, typer.Option("--replan-time", min=0.001, max=600.0, help="--dynamic: wall-clock budget of each re-plan [s] (default 0.04; with --timed 0.02).")] = None,
    rejoin: Annotated[bool, typer.Option("--rejoin/--no-rejoin", help="--dynamic: re-plan locally first, to the path past the blocked stretch; then to the goal.")] = True,
    timed: Annotated[bool, typer.Option("--timed", help="--dynamic: follow timed trajectories (UR5e limits; see kgp simulate --timed) instead of --speed.")] = False,
    prediction: PredictionOption = "known",
    body_speed: BodySpeed = 1.6,
    hand_speed: HandSpeed = 2.0,
    sensing_noise: SensingNoise = 0.0,
    sensing_latency: SensingLatency = 0.0,
) -> None:
    """Benchmark the neural planners against OMPL's under the paper's protocol; write runs.csv, summaries, plots, ompl.db.

    With --dynamic: the paper's section V-B, executing plans among the worker's moving arm; writes runs.csv,
    replans.csv, summary.md, summary.json.
    """
    if dynamic:
        if problems_dir is not None:
            from kgp.errors import InputError

            raise InputError("--dynamic draws its episodes in one --workspace; --problems is for the static benchmark")
        from kgp.simulate import SimulationConfig
        from kgp.simulate.config import execution_defaults

        lookahead, replan_time = execution_defaults(timed, lookahead, replan_time)
        config = SimulationConfig(rate_hz=rate, speed_rad_s=speed, lookahead_s=lookahead, episode_time_s=episode_time,
                                  replan_time_s=replan_time, rejoin=rejoin, timed=timed,
                                  **prediction_settings(prediction, body_speed, hand_speed, sensing_noise, sensing_latency))
        from kgp.bench.dynamic import make_rows

        make_rows(planners)  # a misspelt row is the user's first error, before anything about the folder
        out = out if out is not None else Path("bench-dynamic")
        with output_lock(out, folder=True):  # one writer per folder
            # no journal: whatever the folder holds is some other run's, and is kept without --force
            _refuse_outputs(out, DYNAMIC_OUTPUTS, force)
            _bench_dynamic(workspace, motion_csv, episodes, planners, model, out, config, seed, backend)
        return
    out = out if out is not None else Path("bench")
    with output_lock(out, folder=True):  # one writer per folder: a second run is refused, not interleaved
        _bench_static(data, workspace, per, limit, planners, against, margins, max_time, reference_time, model, out,
                      split, resolution, seed, jobs, ray, ray_address, fresh, force, backend, motion_check,
                      allow_trivial=allow_trivial, problems_dir=problems_dir, queries=queries)


#: What a static run writes in --out (besides its journal) and what --dynamic writes.
STATIC_OUTPUTS = ("runs.csv", "summary.md", "summary.json", "workspaces.csv", "cost.png", "time.png",
                  "success_by_workspace.png", "ompl.db", "ompl-logs")
DYNAMIC_OUTPUTS = ("runs.csv", "replans.csv", "summary.md", "summary.json")


def _refuse_outputs(out: Path, names: tuple[str, ...], force: bool) -> None:
    """Refuse to replace reports in ``out`` that no journal of this command accounts for, unless ``force``."""
    from kgp.errors import FileExistsKgpError

    there = [name for name in names if (out / name).exists()]
    if there and not force:
        raise FileExistsKgpError(f"{out / there[0]} (and {len(there) - 1} more report file(s))" if len(there) > 1 else out / there[0])


def _bench_static(data, workspace, per, limit, planners, against, margins, max_time, reference_time, model, out,
                  split, resolution, seed, jobs, ray, ray_address, fresh, force, backend: str = "fast",
                  motion_check: str = "sampled", allow_trivial: bool = False, problems_dir: Path | None = None,
                  queries: str = "uniform") -> None:
    """``kgp bench`` without --dynamic, once the lock on ``out`` is held."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    from kgp.bench.ompldb import write_ompl_db
    from kgp.bench.protocol import make_rows
    from kgp.bench.report import write_report
    from kgp.bench.runner import JOURNAL_NAME, BenchSettings, run_bench
    from kgp.collision import check_motion_check
    from kgp.planner.registry import planner_names

    # `--planners none`: OMPL rows only (a robot no shipped model was trained for)
    neural = [] if planners == ["none"] else planners if planners else planner_names(needs_model=True)
    rows = make_rows(neural, against if against is not None else ["rrt", "rrtstar", "bfmt"],
                     margins if margins is not None else [0.1, 0.3])
    problems = _static_problems(data, workspace, per, limit, split, resolution, seed, backend, allow_trivial, problems_dir,
                                queries)
    for line in problems.refused:  # an end in collision: every row refuses that problem, the rest run
        err_console.print(f"note: {line}; counted as refused", soft_wrap=True, highlight=False)
    model_source, model_name = _bench_model(rows, problems, model)
    settings = BenchSettings(rows=tuple(r.label for r in rows), max_time_s=max_time, seed=seed,
                             resolution_rad=resolution or problems.resolution_rad, reference_time_s=reference_time,
                             source=problems.source, model=model_name, backend=backend,
                             motion_check=check_motion_check(motion_check, backend))
    if not (out / JOURNAL_NAME).exists():  # a journal (resumed) accounts for the reports; otherwise they are another run's
        _refuse_outputs(out, STATIC_OUTPUTS, force or fresh)
    if fresh:
        (out / JOURNAL_NAME).unlink(missing_ok=True)
    progress = Progress(TextColumn("[bold]bench"), BarColumn(), MofNCompleteColumn(), TextColumn("problems"),
                        TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(), console=err_console, transient=True)
    task = None

    def started(done: int, total: int) -> None:
        nonlocal task
        task = progress.add_task("bench", total=total, completed=done)

    with progress:
        run = run_bench(out, problems, settings, model_source, jobs=jobs, ray_address=ray_address if ray else None,
                        on_start=started, on_result=lambda _outcome: progress.advance(task))
    meta = {"source": problems.source, "max_time_s": max_time, "seed": seed, "resolution_rad": settings.resolution_rad,
            "backend": settings.backend, "motion_check": settings.motion_check, "reference_time_s": reference_time, "model": model_name, "workers": run.workers, "wall_s": run.wall_s,
            "planned": run.planned, "cpus": os.cpu_count(), **({"refused_problems": list(problems.refused)} if problems.refused else {})}
    records = run.records
    summary = write_report(out, records, list(settings.rows), meta)
    write_ompl_db(out, records, list(settings.rows), meta)
    _print_summary(summary, run)
    console.print(f"wrote {out}/runs.csv, summary.md, summary.json, workspaces.csv, cost.png, time.png, "
                  "success_by_workspace.png, ompl-logs/, ompl.db")


def _static_problems(data, workspace, per, limit, split, resolution, seed, backend: str, allow_trivial: bool,
                     problems_dir: Path | None, queries: str = "uniform"):
    """The problems of a static run: problem files, fresh pairs on --workspace files, or a dataset's split."""
    from kgp.bench.problems import dataset_problems, file_problems, fresh_problems
    from kgp.errors import InputError
    from kgp.world.workspace import load_workspace

    if problems_dir is not None:
        if workspace or allow_trivial or queries != "uniform":
            raise InputError("--problems takes its workspaces and queries from the problem files; give it without "
                             "--workspace, --allow-trivial and --queries")
        return file_problems(problems_dir, resolution=resolution or 0.01, limit=limit, backend=backend)
    if workspace:
        scenes = [load_workspace(path) for path in workspace]
        return fresh_problems(scenes, per, seed=seed, resolution=resolution or 0.01, limit=limit, backend=backend,
                              allow_trivial=allow_trivial, queries=queries)
    if queries != "uniform":
        raise InputError("--queries applies to fresh problems (--workspace); a dataset's queries were drawn when it was "
                         "made (kgp oracle --queries)")
    if allow_trivial:
        raise InputError("--allow-trivial applies to fresh problems (--workspace); a dataset's pairs were chosen when it "
                         "was made (kgp oracle --allow-trivial)")
    return dataset_problems(data, split=split, limit=limit)


def _bench_model(rows, problems, model) -> tuple[Any, str]:
    """(the checkpoint the workers load or None, its name with hash for the settings) for these rows."""
    robots = sorted({w.robot for w in problems.workspaces.values()})
    neural = any(r.needs_model for r in rows)
    if not (neural or (any(r.margin is not None for r in rows) and _model_fits(model, robots))):
        return None, ""
    from kgp.errors import InputError
    from kgp.model import sha256_file
    from kgp.planner.models import model_file, resolve_model

    path = model_file(model)
    for robot in robots:  # fail early, in one line, on a missing or broken checkpoint or another robot's
        network = resolve_model(model, robot)
    try:
        _refuse_unrepairable(rows, problems.workspaces, network)
    except InputError:
        if neural:
            raise
        return None, ""  # margin rows alone: kg-b cannot give their reference here; a long RRT* run does
    # the checkpoint's hash, so that a rerun with another model of the same name is refused, not mixed in
    return str(path), f"{path} (sha256 {sha256_file(path)[:16]})"


def _print_summary(summary: dict[str, Any], run) -> None:
    """The paper's table and the success per workspace, on stdout."""
    from kgp.bench.report import TABLE_HEADER, table_rows, workspace_rows
    from kgp.cli._tables import print_table

    print_table(f"kgp bench: {summary['problems']} problems, {run.planned} run now in {run.wall_s:.1f} s on {run.workers} worker(s)",
                TABLE_HEADER, table_rows(summary))
    print_table("success per workspace", *workspace_rows(summary))


def _refuse_unrepairable(rows, workspaces: dict, network) -> None:
    """Refuse, before any problem runs, a neural row whose repair step cannot take a workspace's robot.

    The margin rows take kg-b's cost as their reference, so kg-b counts as a row where they are.
    Asking the repair itself (:class:`kgp.planner.repair.Projector`) keeps its rule in one place.
    """
    from kgp.collision import CollisionChecker
    from kgp.errors import InputError
    from kgp.planner.registry import make_planner
    from kgp.planner.repair import Projector

    names = {r.planner: r.planner for r in rows if r.needs_model}
    if any(r.margin is not None for r in rows):
        names.setdefault("kg-b", "kg-b (the margin rows' reference)")
    repairing = [label for name, label in names.items() if make_planner(name, model=network).options.repair]
    if not repairing:
        return
    for workspace in {w.robot: w for w in workspaces.values()}.values():  # one workspace per robot
        with CollisionChecker(workspace) as checker:
            try:
                Projector(checker, make_planner("kg-b", model=network).options.repair_options)
            except InputError as exc:
                raise InputError(f"{', '.join(repairing)}: {exc}; choose rows without repair (--planners kg-b-paper "
                                 "or none, and no margin rows beside a neural row)") from None


def _model_fits(model: Path | None, robots: list[str]) -> bool:
    """Whether the model was trained for every robot of the problems: margin rows alone then take kg-b's cost
    as their reference; otherwise they fall back to the oracle's or a long RRT* run's (kgp.bench.runner)."""
    from kgp.model import load_checkpoint
    from kgp.planner.models import model_file

    trained_for = load_checkpoint(model_file(model), robot=None)["robot"]  # a broken file is refused here, in one line
    return all(robot == trained_for for robot in robots)


def _bench_dynamic(workspace: list[Path] | None, motion_csv: Path | None, episodes: int, planners: list[str] | None,
                   model: Path | None, out: Path, config, seed: int, backend: str = "fast") -> None:
    """``kgp bench --dynamic``: every row on the same seeded episodes, one after another in this process."""
    import time

    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from kgp.bench.dynamic import TABLE_HEADER, make_episodes, make_rows, run_dynamic, table_rows, write_dynamic_report
    from kgp.cli._tables import print_table
    from kgp.collision import CollisionChecker
    from kgp.errors import InputError
    from kgp.human import load_scene_with_arm

    if not workspace or len(workspace) != 1:
        raise InputError("--dynamic needs exactly one --workspace")
    scene, motion, motion_path = load_scene_with_arm(workspace[0], motion_csv)
    rows = make_rows(planners)
    network = None
    if any(r.needs_model for r in rows):
        from kgp.model import sha256_file
        from kgp.planner.models import model_file, resolve_model

        network = resolve_model(model, scene.robot)
        model_name = f"{model_file(model)} (sha256 {sha256_file(model_file(model))[:16]})"
    else:
        model_name = ""
    with CollisionChecker(scene, backend=backend) as checking:
        chosen = make_episodes(checking, motion, episodes, seed=seed, horizon_s=config.episode_time_s)
    progress = Progress(TextColumn("[bold]bench --dynamic"), BarColumn(), MofNCompleteColumn(), TextColumn("episodes"),
                        TimeElapsedColumn(), console=err_console, transient=True)
    began = time.perf_counter()
    with progress:
        task = progress.add_task("episodes", total=len(rows) * len(chosen))
        runs, calls = run_dynamic(scene, motion, chosen, rows, config, model=network, seed=seed,
                                  on_result=lambda _record: progress.advance(task), backend=backend)
    meta = {"workspace": scene.name, "motion": str(motion_path), "seed": seed, "backend": backend, "config": config.to_dict(),
            "model": model_name, "wall_s": time.perf_counter() - began, "cpus": os.cpu_count(), "workers": 1}
    summary = write_dynamic_report(out, runs, calls, [r.label for r in rows], meta)
    statuses = TABLE_HEADER.index("Statuses")  # prose: "solved 3, timeout 2" may wrap
    print_table(f"kgp bench --dynamic: {summary['episodes']} episodes in {scene.name}, {meta['wall_s']:.1f} s "
                f"(paper: {summary['paper_success_rate'] * 100:.1f}% success)", TABLE_HEADER, table_rows(summary),
                left=(0, statuses), wrap=(statuses,))
    console.print(f"wrote {out}/runs.csv, replans.csv, summary.md, summary.json")
