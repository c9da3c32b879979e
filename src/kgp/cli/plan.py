"""``kgp plan``: plan one query with any registered planner."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from kgp.cli._common import (
    Backend,
    Force,
    Jobs,
    ModelPath,
    MotionCheck,
    PlannerOption,
    Port,
    Seed,
    check_outputs,
    console,
    query,
)
from kgp.cli._tables import key_values, print_rows
from kgp.planner.catalog import help_list

PlannerName = Annotated[str | None, typer.Option("--planner", help=f"Default kg-b (kg-b-fast with --queries): {help_list()} (docs/bench.md, 'Planners', says what each is).")]
def plan(
    workspace: Annotated[Path | None, typer.Option("--workspace", "-w", help="Workspace YAML.")] = None,
    problem: Annotated[Path | None, typer.Option("--problem", help="A problem file (kgp-problem/1: workspace, start, goal) instead of --workspace, --start and --goal.")] = None,
    start: Annotated[str, typer.Option("--start", help="q1,...,q6 [rad], or 'random'.")] = "random",
    goal: Annotated[str, typer.Option("--goal", help="q1,...,q6 [rad], or 'random'.")] = "random",
    start_pose: Annotated[str | None, typer.Option("--start-pose", help="x,y,z [m],rx,ry,rz [rad]: tool0 (the TCP where the workspace has a tool) in the robot base frame (the pendant's rotation vector); instead of --start.")] = None,
    goal_pose: Annotated[str | None, typer.Option("--goal-pose", help="x,y,z [m],rx,ry,rz [rad]: tool0 (the TCP where the workspace has a tool) in the robot base frame; instead of --goal.")] = None,
    ik_mode: Annotated[str, typer.Option("--ik", help="closest: plan to the valid IK solution nearest the start; all: try every one, nearest first, each with --time, until one plans.")] = "closest",
    planner: PlannerName = None,
    option: PlannerOption = None,
    model: ModelPath = None,
    time_limit: Annotated[float, typer.Option("--time", min=0.001, help="Wall-clock limit [s].")] = 2.0,
    out: Annotated[Path | None, typer.Option("--out", help="Write the path JSON here.")] = None,
    render: Annotated[Path | None, typer.Option("--render", help="Write a GIF of the motion here.")] = None,
    render_view: Annotated[str, typer.Option("--render-view", help="The GIF's view: auto, front, side, top or iso (kgp workspace show --view).")] = "auto",
    render_size: Annotated[str, typer.Option("--render-size", help="The GIF's WIDTHxHEIGHT [px].")] = "480x360",
    view: Annotated[bool, typer.Option("--view", help="Open a solved plan in kgp view's browser page (the view extra) until Ctrl-C.")] = False,
    port: Port = 8080,
    trajectory: Annotated[Path | None, typer.Option("--trajectory", help="Also time the path (UR5e limits, 500 Hz) and write it here: .csv, .json or .script (see kgp trajectory).")] = None,
    trajectory_format: Annotated[str | None, typer.Option("--trajectory-format", help="csv, json or urscript (default: from the --trajectory suffix).")] = None,
    seed: Seed = 0,
    backend: Backend = "fast",
    motion_check: MotionCheck = "sampled",
    degrees: Annotated[bool, typer.Option("--degrees", help="--start/--goal (and --queries) are in degrees.")] = False,
    queries: Annotated[Path | None, typer.Option("--queries", help="A CSV of queries (start_q1..start_q6,goal_q1..goal_q6 [rad]) planned on all cores into --out, one JSON line per query (kgp-plans/1); a stopped run resumes.")] = None,
    jobs: Jobs = 0,
    force: Force = False,
) -> None:
    """Plan a collision-free motion and print a summary (or every query of --queries FILE.csv)."""
    from kgp.collision import CollisionChecker
    from kgp.planner.models import resolve_model
    from kgp.planner.registry import make_planner, needs_model, parse_options
    from kgp.world.workspace import load_workspace

    if queries is not None:
        from kgp.cli.plan_queries import plan_queries

        others = {"--problem": problem is not None, "--start": start != "random", "--goal": goal != "random",
                  "--start-pose": start_pose is not None, "--goal-pose": goal_pose is not None, "--render": render is not None,
                  "--view": view, "--trajectory": trajectory is not None}
        name = planner or "kg-b-fast"
        return plan_queries(queries, workspace, out, name, parse_options(name, option or []), model, time_limit, seed,
                            backend, motion_check, degrees, jobs, force, others)

    planner = planner or "kg-b"
    options = parse_options(planner, option or [])  # refused before any work
    posed = _problem(problem, workspace, start, goal, start_pose, goal_pose)
    scene = posed.workspace if posed is not None else load_workspace(workspace)
    check_outputs({"--out": out, "--render": render, "--trajectory": trajectory}, force)  # before any work
    look = _looks(render_view, render_size, view, port)
    if trajectory is not None:
        from kgp.trajectory import format_for

        trajectory_format = format_for(trajectory, trajectory_format)  # refuse an unknown format before planning
    network = resolve_model(model, scene.robot) if needs_model(planner) else None
    chosen = make_planner(planner, model=network, **options)
    with CollisionChecker(scene, backend=backend, motion_check=motion_check) as checker:
        from kgp.planner.warm import warm_up

        warm_up(checker, network)  # the first query's time limit is not spent loading kernels
        if posed is not None:
            posed.check_free(checker, str(problem))  # in collision: one line that says which end touches what
            pairs = [(posed.start.copy(), posed.goal.copy())]
        else:
            pairs = _queries(checker, start, goal, start_pose, goal_pose, ik_mode, degrees, seed)
        for attempt, (q_start, q_goal) in enumerate(pairs if ik_mode == "all" else pairs[:1], 1):  # noqa: B007 - read after the loop
            result = chosen.plan(checker, q_start, q_goal, time_limit=time_limit, seed=seed)
            if result.success:
                break
    table = key_values(f"{planner} on {scene.name}")
    table.add_row("status", ("[green]" if result.success else "[red]") + result.status + ("" if not result.reason else f" ({result.reason})"))
    table.add_row("start \\[rad]", np.array2string(q_start, precision=3, separator=", "))
    table.add_row("goal \\[rad]", np.array2string(q_goal, precision=3, separator=", "))
    table.add_row("planning time", f"{result.planning_time_s * 1000:.1f} ms")
    if options:
        table.add_row("options", ", ".join(f"{key}={value}" for key, value in options.items()))
    if start_pose is not None or goal_pose is not None:
        table.add_row("ik", f"pair {attempt} of {len(pairs)} valid start/goal solution pairs, nearest first (--ik {ik_mode})")
    if result.success:
        table.add_row("waypoints", str(len(result.waypoints)))
        table.add_row("flange path", f"{result.ee_path_length_m:.3f} m")
        table.add_row("joint path", f"{result.joint_path_length_rad:.3f} rad")
    table.add_row("collision checks", str(result.collision_checks))
    if result.network_calls:
        table.add_row("network calls", str(result.network_calls))
    if result.repaired:
        table.add_row("repaired stretches", ", ".join(f"{i}-{j}" for i, j in result.repaired))
    print_rows(table)
    _write_outputs(result, scene, planner, (q_start, q_goal), out, trajectory, trajectory_format, render,
                   posed.workspace_path if posed is not None else workspace, look)
    if not result.success:
        raise typer.Exit(1)
    if view:
        _serve(scene, result.waypoints, port)


def _looks(render_view: str, render_size: str, view: bool, port: int) -> tuple[str, tuple[int, int]]:
    """The GIF's view and size, checked before planning; with ``view``, the viewer's port is refused now if taken."""
    from kgp.pictures.camera import check_view, parse_size

    look = (check_view(render_view, "--render-view"), parse_size(render_size, "--render-size"))
    if view:
        from kgp.viewer.server import check_port, import_viser

        import_viser()  # the view extra is there
        check_port(port)
    return look


def _serve(scene, waypoints, port: int) -> None:
    from kgp.cli._common import serve_viewer
    from kgp.robot import get_robot
    from kgp.viewer.scene import timed_path

    serve_viewer(scene, timed_path(waypoints, get_robot(scene.robot), "kgp plan"), port)


def _write_outputs(result, scene, planner: str, query: tuple, out: Path | None, trajectory: Path | None,
                   trajectory_format: str | None, render: Path | None, workspace_file=None,
                   look: tuple = ("auto", (480, 360))) -> None:
    """The path JSON (always), the trajectory and the GIF (of a solved plan), all or none: each is written
    to a temporary file first and renamed over its output only once every one is written. The path JSON
    names ``workspace_file`` (the workspace YAML), so ``kgp trajectory`` re-checks it there."""
    from kgp.files.atomic import staged_outputs
    from kgp.planner.pathfile import write_path

    wanted = {"out": out, **({"trajectory": trajectory, "render": render} if result.success else {})}
    wanted = {key: path for key, path in wanted.items() if path is not None}
    timing = None
    with staged_outputs(list(wanted.values())) as temporaries:
        staged = dict(zip(wanted, temporaries))
        if "out" in staged:
            write_path(staged["out"], result, scene.name, *query, robot=scene.robot, workspace_file=workspace_file)
        if "trajectory" in staged:
            from kgp.cli.trajectory import timed
            from kgp.robot import get_robot
            from kgp.trajectory import Checked

            timing, _ = timed(result.waypoints, staged["trajectory"], get_robot(scene.robot), trajectory_format,  # settle() checked it
                              source={"workspace": scene.name, "planner": planner}, checked=Checked(scene.robot, scene.name))
        if "render" in staged:
            from kgp.pictures.render import render_path

            render_path(scene, result.waypoints, staged["render"], width=look[1][0], height=look[1][1], view=look[0])
    for key, path in wanted.items():
        if key == "trajectory":
            from kgp.cli.trajectory import summary_table

            print_rows(summary_table(timing, f"trajectory ({trajectory_format})"))
        console.print(f"wrote {path}")
    for key, path, what in (("trajectory", trajectory, "trajectory to write"), ("render", render, "motion to render")):
        if path is not None and key not in wanted:
            console.print(f"no {what} (the plan failed)")


def _problem(path: Path | None, workspace: Path | None, start: str, goal: str, start_pose: str | None,
             goal_pose: str | None):
    """The problem file's query (None without ``--problem``); refuses --problem with the options it replaces."""
    from kgp.errors import InputError

    if path is None:
        if workspace is None:
            raise InputError("give --workspace (with --start/--goal or their poses) or --problem")
        return None
    given = [name for name, value in (("--workspace", workspace), ("--start-pose", start_pose), ("--goal-pose", goal_pose))
             if value is not None] + [name for name, value in (("--start", start), ("--goal", goal)) if value != "random"]
    if given:
        raise InputError(f"--problem gives the workspace, start and goal; drop {', '.join(given)}")
    from kgp.world.problem import load_problem

    return load_problem(path)


def _queries(checker, start: str, goal: str, start_pose: str | None, goal_pose: str | None, ik_mode: str,
             degrees: bool, seed: int) -> list:
    """The start/goal pairs [rad] to plan, nearest first (several only with a pose)."""
    from kgp.cli._common import query_configuration
    from kgp.errors import InputError

    if ik_mode not in ("closest", "all"):
        raise InputError(f"--ik must be closest or all, got {ik_mode!r}")
    if start_pose is None and goal_pose is None:
        return [query(start, goal, degrees, checker, seed)]
    from kgp.planner.poses import pose_queries
    from kgp.robot.ik import Pose

    ends = []
    for text, pose, what in ((start, start_pose, "--start"), (goal, goal_pose, "--goal")):
        if pose is not None and text != "random":
            raise InputError(f"give {what} or {what}-pose, not both")
        ends.append(Pose.from_text(pose, f"{what}-pose") if pose is not None else query_configuration(text, what, degrees, checker))
    return pose_queries(checker, ends[0], ends[1], np.random.default_rng(seed))
