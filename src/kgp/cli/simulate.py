"""``kgp simulate``: execute a plan among the worker's moving arm, re-planning when a collision is coming."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from kgp.cli._common import Backend, Force, ModelPath, Seed, check_outputs, console, query
from kgp.cli._tables import key_values, print_rows
from kgp.files.atomic import staged_outputs
from kgp.planner.catalog import help_list

MotionOption = Annotated[Path | None, typer.Option("--motion", "--human", help="Motion CSV of the worker's arm (default: the workspace's human.motion; --human: its old name, kept).")]
Rate = Annotated[float, typer.Option("--rate", min=1.0, max=1000.0, help="Control rate [Hz].")]
Speed = Annotated[float, typer.Option("--speed", min=0.001, max=10.0, help="Largest joint speed [rad/s].")]
Lookahead = Annotated[float | None, typer.Option("--lookahead", min=0.0, max=10.0, help="Look-ahead of the collision check [s] (default 0.5; with --timed 1.0).")]
EpisodeTime = Annotated[float, typer.Option("--episode-time", "--time-limit", min=0.001, max=3600.0, help="Simulated time to reach the goal [s] (--time-limit: its old name, kept).")]
ReplanTime = Annotated[float | None, typer.Option("--replan-time", min=0.001, max=600.0, help="Wall-clock budget of each re-plan [s] (default 0.04; with --timed 0.02).")]
Rejoin = Annotated[bool, typer.Option("--rejoin/--no-rejoin", help="Re-plan locally first, to the path past the blocked stretch; then to the goal.")]
PredictionOption = Annotated[str, typer.Option("--prediction", help="With --timed, what the robot knows of the arm: known (its motion, the future included) or bounded (the sensed pose, and where it can reach at --body-speed / --hand-speed).")]
BodySpeed = Annotated[float, typer.Option("--body-speed", min=0.0, max=10.0, help="bounded: largest speed of the upper arm and forearm [m/s] (1.6: ISO 13855's walking speed; its upper-limb 2.0 is the strict reading).")]
HandSpeed = Annotated[float, typer.Option("--hand-speed", min=0.0, max=10.0, help="bounded: largest speed of the hand [m/s] (ISO 13855: 2.0).")]
SensingNoise = Annotated[float, typer.Option("--sensing-noise", min=0.0, max=0.2, help="bounded: largest error of each sensed joint position [m].")]
SensingLatency = Annotated[float, typer.Option("--sensing-latency", min=0.0, max=1.0, help="bounded: age of the sensed pose at each tick [s].")]


def prediction_settings(prediction: str, body_speed: float, hand_speed: float, sensing_noise: float,
                        sensing_latency: float) -> dict:
    """The SimulationConfig fields of the prediction options (shared with ``kgp bench --dynamic``)."""
    return {"prediction": prediction, "body_speed_m_s": body_speed, "hand_speed_m_s": hand_speed,
            "sensing_noise_m": sensing_noise, "sensing_latency_s": sensing_latency}


def _streamed(stream: Path, wait: float):
    """The arm's motion from ``--stream``: JSON lines on standard input (``-``) or a CSV tailed as it grows."""
    import sys

    from kgp.human.stream import StreamedMotion, csv_rows, json_rows

    if str(stream) == "-":
        return StreamedMotion(json_rows(sys.stdin), "<stdin>"), "-"
    return StreamedMotion(csv_rows(stream, wait), str(stream)), str(stream)


def simulate(
    workspace: Annotated[Path, typer.Option("--workspace", "-w", help="Workspace YAML (its human: section gives the arm; else the default worker).")],
    motion_csv: MotionOption = None,
    stream: Annotated[Path | None, typer.Option("--stream", help="The arm as a sensor streams it, instead of --motion: a motion CSV tailed as it grows, or - for JSON lines on standard input (docs/formats.md).")] = None,
    stream_wait: Annotated[float, typer.Option("--stream-wait", min=0.0, max=3600.0, help="--stream CSV: the stream ends when the file has not grown for this long [s].")] = 1.0,
    start: Annotated[str, typer.Option("--start", help="q1,...,q6 [rad], or 'random'.")] = "random",
    goal: Annotated[str, typer.Option("--goal", help="q1,...,q6 [rad], or 'random'.")] = "random",
    planner: Annotated[str, typer.Option("--planner", help=f"Planner of the first plan and every re-plan: {help_list()} (the *-simplify ones shorten their path, as kgp plan's do).")] = "kg-b",
    no_replan: Annotated[bool, typer.Option("--no-replan", help="Follow the first plan blindly (the paper's baseline).")] = False,
    model: ModelPath = None,
    t0: Annotated[float, typer.Option("--t0", help="Motion time [s] at which the episode starts.")] = 0.0,
    rate: Rate = 30.0,
    speed: Speed = 1.0,
    lookahead: Lookahead = None,
    episode_time: EpisodeTime = 30.0,
    replan_time: ReplanTime = None,
    rejoin: Rejoin = True,
    timed: Annotated[bool, typer.Option("--timed", help="Follow the timed trajectory (UR5e limits pi rad/s, 5 rad/s^2; stops at waypoints; brakes before re-plans) instead of --speed.")] = False,
    prediction: PredictionOption = "known",
    body_speed: BodySpeed = 1.6,
    hand_speed: HandSpeed = 2.0,
    sensing_noise: SensingNoise = 0.0,
    sensing_latency: SensingLatency = 0.0,
    out: Annotated[Path | None, typer.Option("--out", help="Write the episode JSON (kgp-episode/1) here.")] = None,
    render: Annotated[Path | None, typer.Option("--render", help="Write a GIF of the episode here.")] = None,
    fps: Annotated[float, typer.Option("--fps", min=1.0, max=60.0, help="GIF frames per second of simulated time.")] = 10.0,
    seed: Seed = 0,
    backend: Backend = "fast",
    degrees: Annotated[bool, typer.Option("--degrees", help="--start/--goal are in degrees.")] = False,
    force: Force = False,
) -> None:
    """Plan, then follow the path at a bounded joint speed while the arm moves; re-plan when a collision is coming."""
    from kgp.collision import CollisionChecker
    from kgp.errors import InputError
    from kgp.human import load_scene_with_arm
    from kgp.human.loader import with_arm
    from kgp.planner.models import resolve_model
    from kgp.planner.registry import make_replanner, needs_model
    from kgp.simulate import SimulationConfig
    from kgp.simulate import simulate as run_episode
    from kgp.simulate.config import execution_defaults
    from kgp.simulate.episodefile import write_episode

    if stream is not None and motion_csv is not None:
        raise InputError("give the arm's motion once: --motion FILE or --stream FILE|-")
    check_outputs({"--out": out, "--render": render}, force)  # before any work
    lookahead, replan_time = execution_defaults(timed, lookahead, replan_time)
    config = SimulationConfig(rate_hz=rate, speed_rad_s=speed, lookahead_s=lookahead, episode_time_s=episode_time,
                              replan_time_s=replan_time, replan=not no_replan, rejoin=rejoin, timed=timed,
                              **prediction_settings(prediction, body_speed, hand_speed, sensing_noise, sensing_latency))
    if stream is None:
        scene, motion, motion_path = load_scene_with_arm(workspace, motion_csv)
    else:
        scene = with_arm(workspace)
        motion, motion_path = _streamed(stream, stream_wait)
    network = resolve_model(model, scene.robot) if needs_model(planner) else None
    chosen = make_replanner(planner, model=network)
    with CollisionChecker(scene, backend=backend) as checker:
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
    if np.isfinite(result.min_separation_m):
        table.add_row("separation kept", f"{result.min_separation_m * 1000:.0f} mm (least robot-arm distance)")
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
