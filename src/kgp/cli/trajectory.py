"""``kgp trajectory``: time a path file within its robot's joint limits and write it for a controller.

The path is re-checked first, in the workspace it was planned in: ``-w`` if given, else the
workspace file the path names (``workspace_file``, written by ``kgp plan``), else the shipped
workspace of its name (``kgp demo``'s paths); a path whose workspace cannot be found is
refused. ``--unchecked`` is the only way to skip the collision check, and the files then say
so. The joint limits are checked always. The timing keeps the limits of the path's robot (the
workspace's; without a workspace, the one the path file names): its speeds and accelerations
(:meth:`kgp.trajectory.Limits.of`), scaled by the options.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kgp.cli._common import Force, console, refuse_overwrite
from kgp.cli._tables import Rows, key_values, print_rows

FormatOption = Annotated[str | None, typer.Option("--format", help="csv, json (ROS JointTrajectory layout) or urscript (servoj stream); default: from the suffix (.csv, .json, .script/.urscript).")]


def timed(waypoints, out: Path, robot, fmt: str | None = None, rate: float = 500.0, velocity_scale: float = 1.0,
          acceleration_scale: float = 1.0, jerk: float | None = None, source: dict | None = None, checked=None):
    """Time ``waypoints`` within ``robot``'s limits (a :class:`kgp.robot.Robot`) and write them to ``out``;
    return (trajectory, format written).

    ``checked`` (a :class:`kgp.trajectory.Checked`): what the path was checked against; the files
    say it (none given: they say the path was not collision-checked).
    """
    from kgp.trajectory import Checked, Limits, format_for, time_parameterise, write_trajectory

    fmt = format_for(out, fmt)  # an unknown format is refused before any work
    limits = Limits.of(robot, velocity_scale, acceleration_scale, jerk)
    trajectory = time_parameterise(waypoints, limits, rate)
    write_trajectory(out, trajectory, fmt, source, checked or Checked())
    return trajectory, fmt


def summary_table(trajectory, title: str, checked=None) -> Rows:
    limits = trajectory.limits
    table = key_values(title)
    table.add_row("samples", f"{len(trajectory)} at {trajectory.rate_hz:g} Hz")
    table.add_row("duration", f"{trajectory.duration_s:.3f} s")
    table.add_row("time-optimal (stop at waypoints)", f"{trajectory.optimal_duration_s:.3f} s (x{trajectory.duration_ratio:.3f})")
    table.add_row("limits", f"v {limits.velocity[0]:.3f} rad/s, a {limits.acceleration[0]:.3f} rad/s^2, "
                  + ("no jerk limit" if limits.jerk is None else f"j {limits.jerk[0]:g} rad/s^3"))
    table.add_row("waypoints (stops)", str(len(trajectory.waypoints)))
    if checked is not None:
        table.add_row("checked", f"collisions in {checked.workspace}" if checked.workspace is not None
                      else "[red]NOT collision-checked[/red] (--unchecked)")
    return table


def trajectory(
    path: Annotated[Path, typer.Argument(help="Path JSON (kgp-path/1) from kgp plan --out or kgp demo.")],
    out: Annotated[Path, typer.Option("--out", help="Trajectory file to write.")],
    fmt: FormatOption = None,
    rate: Annotated[float, typer.Option("--rate", help="Sample rate [Hz] (500: the UR e-Series control rate).")] = 500.0,
    velocity_scale: Annotated[float, typer.Option("--velocity-scale", help="Fraction in (0, 1] of the robot's joint speed limits (the UR5e's: pi rad/s).")] = 1.0,
    acceleration_scale: Annotated[float, typer.Option("--acceleration-scale", help="Fraction in (0, 1] of the robot's joint acceleration limits (the UR5e's: 5 rad/s^2).")] = 1.0,
    jerk: Annotated[float | None, typer.Option("--jerk", help="Joint jerk limit [rad/s^3]; default none (acceleration steps, as in the UR controller's own movej).")] = None,
    workspace: Annotated[Path | None, typer.Option("--workspace", "-w", help="Re-check the path in this workspace (default: the one the path file names).")] = None,
    unchecked: Annotated[bool, typer.Option("--unchecked", help="Skip the collision check (joint limits are still checked); the files say the path was not checked.")] = False,
    force: Force = False,
) -> None:
    """Time a path: stop at each waypoint, every sample on the checked path, within the limits."""
    from kgp.errors import TrajectoryError
    from kgp.planner.pathfile import read_path, robot_waypoints
    from kgp.robot import get_robot
    from kgp.trajectory import Checked, Limits, format_for
    from kgp.trajectory.limits import check_scales
    from kgp.trajectory.timing import check_length

    refuse_overwrite(out, force)
    if out.exists() and path.exists() and out.resolve() == path.resolve():
        raise TrajectoryError(f"--out {out} is the path file itself; the trajectory would replace the path")
    format_for(out, fmt)
    check_scales(velocity_scale, acceleration_scale, jerk)  # the options are refused before any file is read
    data = read_path(path)
    if not data.get("success") or len(data["waypoints"]) == 0:
        said = f"success {str(data.get('success')).lower()}, status {data.get('status', '?')[:40]}, {len(data['waypoints'])} waypoints"
        raise TrajectoryError(f"{path}: the path is not solved ({said}): nothing to time")
    scene = None if unchecked and workspace is None else _workspace(data, workspace, path)
    robot = get_robot(scene.robot) if scene is not None else _path_robot(data, path)
    waypoints = robot_waypoints(data["waypoints"], robot, path)
    limits = Limits.of(robot, velocity_scale, acceleration_scale, jerk)  # the path's robot's own limits
    check_length(waypoints, limits, rate)  # a trajectory over the sample cap is refused before the collision check
    if not unchecked:
        _recheck(waypoints, scene, path)
    checked = Checked(robot.name, None if unchecked else scene.name)
    source = {"path": str(path), "workspace": data.get("workspace"), "planner": data.get("planner")}
    result, written = timed(waypoints, out, robot, fmt, rate, velocity_scale, acceleration_scale, jerk, source, checked)
    print_rows(summary_table(result, f"{path.name} -> {out.name} ({written})", checked))
    console.print(f"wrote {out}")


def _path_robot(data: dict, path: Path):
    """The robot the path file names (``robot``; files without it are the UR5e's)."""
    from kgp.errors import InputError, TrajectoryError
    from kgp.robot import get_robot

    try:
        return get_robot(data.get("robot") or "ur5e", relative_to=Path(path).absolute().parent)
    except InputError as exc:
        raise TrajectoryError(f"{path}: robot: {exc}; or give the workspace with -w") from None


def _workspace(data: dict, given: Path | None, path: Path):
    """The workspace to re-check the path in: ``-w``, else the file the path names, else the shipped one of its name."""
    from kgp.errors import TrajectoryError
    from kgp.world.workspace import load_workspace

    name = data.get("workspace")
    hint = "give the workspace with -w WORKSPACE.yaml (or --unchecked to time the path without a collision check)"
    if given is not None:
        scene = load_workspace(given)
    elif data.get("workspace_file"):
        where = Path(path).absolute().parent / data["workspace_file"]
        if not where.exists():  # a FIFO, a device or a folder is refused by the reader, saying which
            raise TrajectoryError(f"{path}: the workspace file it names, {data['workspace_file'][:200]}, is not found; {hint}")
        scene = load_workspace(where)
    else:
        shipped = _shipped_workspace(name)
        if shipped is None:
            planned_in = "no workspace" if name is None else f"workspace {name[:64]!r}"
            raise TrajectoryError(f"{path} was planned in {planned_in}, which is not a shipped workspace and the file names no workspace file; {hint}")
        scene = load_workspace(shipped)
    if name not in (None, scene.name):
        raise TrajectoryError(f"{path} was planned in workspace {name[:64]!r}, not {scene.name!r}")
    return scene


def _shipped_workspace(name: str | None) -> Path | None:
    """The shipped workspace file named ``name`` (``kgp demo`` plans in them), or None."""
    from importlib import resources

    if not name:
        return None
    folder = resources.files("kgp") / "assets" / "workspaces"
    for group in sorted(folder.iterdir(), key=lambda entry: entry.name):
        if group.is_dir():
            for entry in group.iterdir():
                if entry.name.endswith(".yaml") and entry.name[: -len(".yaml")] == name:  # no path is built from the name
                    return Path(str(entry))
    return None


def _recheck(waypoints, scene, path: Path) -> None:
    """Refuse a path whose segments are not all collision-free in ``scene``."""
    from kgp.collision import CollisionChecker
    from kgp.errors import TrajectoryError

    with CollisionChecker(scene) as checker:
        bad = checker.first_invalid_segment(waypoints)
    if bad == -1:
        raise TrajectoryError(f"{path}: its first waypoint is in collision in {scene.name}")
    if bad is not None:
        raise TrajectoryError(f"{path}: segment {bad}-{bad + 1} is in collision in {scene.name}")
