"""``kgp trajectory``: time a path file within the UR5e's joint limits and write it for a controller."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer
from rich.table import Table

from kgp.cli._common import Force, console, refuse_overwrite

FormatOption = Annotated[Optional[str], typer.Option("--format", help="csv, json (ROS JointTrajectory layout) or urscript (servoj stream); default: from the suffix (.csv, .json, .script/.urscript).")]


def timed(waypoints, out: Path, fmt: str | None = None, rate: float = 500.0, velocity_scale: float = 1.0,
          acceleration_scale: float = 1.0, jerk: float | None = None, source: dict | None = None):
    """Time ``waypoints`` and write them to ``out``; return (trajectory, format written)."""
    from kgp.trajectory import Limits, format_for, time_parameterise, write_trajectory

    fmt = format_for(out, fmt)  # an unknown format is refused before any work
    limits = Limits.ur5e(velocity_scale, acceleration_scale, jerk)
    trajectory = time_parameterise(waypoints, limits, rate)
    write_trajectory(out, trajectory, fmt, source)
    return trajectory, fmt


def summary_table(trajectory, title: str) -> Table:
    limits = trajectory.limits
    table = Table(title=title, show_header=False)
    table.add_row("samples", f"{len(trajectory)} at {trajectory.rate_hz:g} Hz")
    table.add_row("duration", f"{trajectory.duration_s:.3f} s")
    table.add_row("time-optimal (stop at waypoints)", f"{trajectory.optimal_duration_s:.3f} s (x{trajectory.duration_ratio:.3f})")
    table.add_row("limits", f"v {limits.velocity[0]:.3f} rad/s, a {limits.acceleration[0]:.3f} rad/s^2, "
                  + ("no jerk limit" if limits.jerk is None else f"j {limits.jerk[0]:g} rad/s^3"))
    table.add_row("waypoints (stops)", str(len(trajectory.waypoints)))
    return table


def trajectory(
    path: Annotated[Path, typer.Argument(help="Path JSON (kgp-path/1) from kgp plan --out or kgp demo.")],
    out: Annotated[Path, typer.Option("--out", help="Trajectory file to write.")],
    fmt: FormatOption = None,
    rate: Annotated[float, typer.Option("--rate", help="Sample rate [Hz] (500: the UR e-Series control rate).")] = 500.0,
    velocity_scale: Annotated[float, typer.Option("--velocity-scale", help="Fraction in (0, 1] of the joint speed limit (pi rad/s).")] = 1.0,
    acceleration_scale: Annotated[float, typer.Option("--acceleration-scale", help="Fraction in (0, 1] of the joint acceleration limit (5 rad/s^2).")] = 1.0,
    jerk: Annotated[Optional[float], typer.Option("--jerk", help="Joint jerk limit [rad/s^3]; default none (acceleration steps, as in the UR controller's own movej).")] = None,
    workspace: Annotated[Optional[Path], typer.Option("--workspace", "-w", help="Re-check every segment of the path in this workspace first.")] = None,
    force: Force = False,
) -> None:
    """Time a path: stop at each waypoint, every sample on the checked path, within the limits."""
    from kgp.errors import TrajectoryError
    from kgp.planner.pathfile import read_path

    refuse_overwrite(out, force)
    data = read_path(path)
    if not data.get("success") or len(data["waypoints"]) == 0:
        status = data.get("status", "?")
        raise TrajectoryError(f"{path}: the path is not solved (status {status}): nothing to time")
    if workspace is not None:
        _recheck(data, workspace, path)
    source = {"path": str(path), "workspace": data.get("workspace"), "planner": data.get("planner")}
    result, written = timed(data["waypoints"], out, fmt, rate, velocity_scale, acceleration_scale, jerk, source)
    console.print(summary_table(result, f"{path.name} -> {out.name} ({written})"))
    console.print(f"wrote {out}")


def _recheck(data: dict, workspace: Path, path: Path) -> None:
    """Refuse a path whose segments are not all collision-free in ``workspace``."""
    from kgp.collision import CollisionChecker
    from kgp.errors import TrajectoryError
    from kgp.workspace import load_workspace

    scene = load_workspace(workspace)
    if data.get("workspace") not in (None, scene.name):
        raise TrajectoryError(f"{path} was planned in workspace {data['workspace']!r}, not {scene.name!r}")
    waypoints = data["waypoints"]
    with CollisionChecker(scene) as checker:
        for i, q in enumerate(waypoints):
            checker.robot.validate(q, f"{path}: waypoint {i}")
        bad = checker.first_invalid_segment(waypoints)
    if bad == -1:
        raise TrajectoryError(f"{path}: its first waypoint is in collision in {scene.name}")
    if bad is not None:
        raise TrajectoryError(f"{path}: segment {bad}-{bad + 1} is in collision in {scene.name}")
