"""``kgp simulate``: execute a plan among the worker's moving arm, re-planning when a collision is coming."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer

from kgp._io import staged_outputs
from kgp.cli._common import Checker, Force, ModelPath, Seed, check_outputs, console, query
from kgp.cli._tables import key_values, print_rows

HumanOption = Annotated[Optional[Path], typer.Option("--human", help="Motion CSV of the worker's arm (default: the workspace's human.motion).")]
Rate = Annotated[float, typer.Option("--rate", min=1.0, max=1000.0, help="Control rate [Hz].")]
Speed = Annotated[float, typer.Option("--speed", min=0.001, max=10.0, help="Largest joint speed [rad/s].")]
Lookahead = Annotated[Optional[float], typer.Option("--lookahead", min=0.0, max=10.0, help="Look-ahead of the collision check [s] (default 0.5; with --timed 1.0).")]
TimeLimit = Annotated[float, typer.Option("--time-limit", min=0.001, max=3600.0, help="Simulated time to reach the goal [s].")]
ReplanTime = Annotated[Optional[float], typer.Option("--replan-time", min=0.001, max=600.0, help="Wall-clock budget of each re-plan [s] (default 0.04; with --timed 0.02).")]
Rejoin = Annotated[bool, typer.Option("--rejoin/--no-rejoin", help="Re-plan locally first, to the path past the blocked stretch; then to the goal.")]


def simulate(
    workspace: Annotated[Path, typer.Option("--workspace", "-w", help="Workspace YAML (its human: section gives the arm; else the default worker).")],
    human: HumanOption = None,
    start: Annotated[str, typer.Option("--start", help="q1,...,q6 [rad], or 'random'.")] = "random",
    goal: Annotated[str, typer.Option("--goal", help="q1,...,q6 [rad], or 'random'.")] = "random",
    planner: Annotated[str, typer.Option("--planner", help="Planner of the first plan and every re-plan: kg-b, kg-hybrid, rrtconnect, ...")] = "kg-b",
    no_replan: Annotated[bool, typer.Option("--no-replan", help="Follow the first plan blindly (the paper's baseline).")] = False,
    model: ModelPath = None,
    t0: Annotated[float, typer.Option("--t0", help="Motion time [s] at which the episode starts.")] = 0.0,
    rate: Rate = 30.0,
    speed: Speed = 1.0,
    lookahead: Lookahead = None,
    time_limit: TimeLimit = 30.0,
    replan_time: ReplanTime = None,
    rejoin: Rejoin = True,
    timed: Annotated[bool, typer.Option("--timed", help="Follow the timed trajectory (UR5e limits pi rad/s, 5 rad/s^2; stops at waypoints; brakes before re-plans) instead of --speed.")] = False,
    out: Annotated[Optional[Path], typer.Option("--out", help="Write the episode JSON (kgp-episode/1) here.")] = None,
    render: Annotated[Optional[Path], typer.Option("--render", help="Write a GIF of the episode here.")] = None,
    fps: Annotated[float, typer.Option("--fps", min=1.0, max=60.0, help="GIF frames per second of simulated time.")] = 10.0,
    seed: Seed = 0,
    checker: Checker = "fast",
    degrees: Annotated[bool, typer.Option("--degrees", help="--start/--goal are in degrees.")] = False,
    force: Force = False,
) -> None:
    """Plan, then follow the path at a bounded joint speed while the arm moves; re-plan when a collision is coming."""
    from kgp.collision import CollisionChecker
    from kgp.human import load_scene_with_arm
    from kgp.planner.registry import is_neural, make_planner
    from kgp.planner.models import resolve_model
    from kgp.simulate import SimulationConfig
    from kgp.simulate.config import execution_defaults
    from kgp.simulate import simulate as run_episode
    from kgp.simulate.episodefile import write_episode

    scene, motion, motion_path = load_scene_with_arm(workspace, human)
    check_outputs({"--out": out, "--render": render}, force)  # before any work
    lookahead, replan_time = execution_defaults(timed, lookahead, replan_time)
    config = SimulationConfig(rate_hz=rate, speed_rad_s=speed, lookahead_s=lookahead, time_limit_s=time_limit,
                              replan_time_s=replan_time, replan=not no_replan, rejoin=rejoin, timed=timed)
    network = resolve_model(model, scene.robot) if is_neural(planner) else None
    chosen = make_planner(planner, model=network, **({} if is_neural(planner) else {"simplify": True}))
    with CollisionChecker(scene, backend=checker) as checker:
        q_start, q_goal = query(start, goal, degrees, checker, seed)
        result = run_episode(checker, motion, q_start, q_goal, chosen, config, t0=t0, seed=seed)
    latencies = result.replan_latencies_s
    table = key_values(f"{planner}{' (no re-planning)' if no_replan else ''} on {scene.name}, motion from t0 = {t0:g} s")
    table.add_row("status", ("[green]" if result.success else "[red]") + result.status + (f" ({result.reason})" if result.reason else ""))
    table.add_row("start \\[rad]", np.array2string(q_start, precision=3, separator=", "))
    table.add_row("goal \\[rad]", np.array2string(q_goal, precision=3, separator=", "))
    if np.isfinite(result.time_to_goal_s):
        table.add_row("time to goal", f"{result.time_to_goal_s:.2f} s")
    table.add_row("contact ticks", str(result.contacts))
    table.add_row("initial plan", f"{result.initial_plan_s * 1000:.1f} ms" if np.isfinite(result.initial_plan_s) else "none")
    table.add_row("re-plans", f"{len(result.replans)} ({sum(r.success for r in result.replans)} solved)")
    if len(latencies):
        table.add_row("re-plan latency", f"median {np.median(latencies) * 1000:.1f} ms, p95 {np.percentile(latencies, 95) * 1000:.1f} ms, "
                      f"max {latencies.max() * 1000:.1f} ms")
    table.add_row("executed flange path", f"{result.path_cost_m:.3f} m")
    print_rows(table)
    wanted = [path for path in (out, render) if path is not None]
    with staged_outputs(wanted) as staged:  # both or neither
        if out is not None:
            write_episode(staged[0], result, scene.name, q_start, q_goal, config, motion=str(motion_path), seed=seed)
        if render is not None:
            from kgp.simulate.render import render_episode

            render_episode(scene, motion, result, staged[-1], fps=fps)
    for path in wanted:
        console.print(f"wrote {path}")
    if not result.success:
        raise typer.Exit(1)
