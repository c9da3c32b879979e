"""``kgp workspace``: write, check and render workspace files."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from kgp.cli._common import Force, Seed, check_outputs, console, parse_configuration, refuse_overwrite
from kgp.cli._tables import Rows, print_rows

app = typer.Typer(rich_markup_mode=None, help="Write, check and render workspace YAML files.", no_args_is_help=True)

ToolOption = Annotated[str | None, typer.Option("--tool", help="The tool on the flange: robotiq-2f85-open, robotiq-2f85-closed, ft300-plate, ft300-2f85-open, vacuum-cup, or a tool file (kgp-tool/1; docs/robot.md, \"Tools\").")]
SrdfOption = Annotated[Path | None, typer.Option("--srdf", help="An SRDF whose disable_collisions pairs between the robot's links are not checked.")]


def _srdf_pairs(srdf: Path | None, robot) -> tuple[tuple[tuple[str, str], ...], str]:
    """(the SRDF's pairs between ``robot``'s links, a note on the pairs left out or "")."""
    if srdf is None:
        return (), ""
    from kgp.geometry.urdf import read_urdf
    from kgp.moveit.srdf import read_srdf, robot_pairs

    kept, dropped = robot_pairs(read_srdf(srdf), read_urdf(robot.urdf_path, strict=False).links)
    note = f"{srdf}: {dropped} disable_collisions pair(s) name links {robot.name} does not have; left out" if dropped else ""
    return tuple(kept), note


@app.command("new")
def new(
    path: Annotated[Path, typer.Argument(help="Where to write the workspace YAML.")],
    template: Annotated[str, typer.Option("--template", help="disassembly (the paper's cell), random, round (the cell with its bin and screwdriver box as cylinders), or a scene family: shelf, bin, cage, table, table-under (docs/workspaces.md).")] = "disassembly",
    seed: Seed = 0,
    name: Annotated[str | None, typer.Option("--name", help="Workspace name (default: the file's stem).")] = None,
    robot: Annotated[str, typer.Option("--robot", help="ur5e, ur5, or a URDF file (docs/robot.md, \"Robots\").")] = "ur5e",
    mount: Annotated[str | None, typer.Option("--mount", help="A scene family's mount: table or pedestal, optionally :HEIGHT of the base above the floor [m] (default: drawn by the seed).")] = None,
    tool: ToolOption = None,
    srdf: SrdfOption = None,
    force: Force = False,
) -> None:
    """Write a new workspace from a template."""
    import dataclasses

    from kgp.collision import CollisionChecker
    from kgp.robot import get_robot
    from kgp.scenes import make_workspace
    from kgp.world.tool import get_tool
    from kgp.world.workspace import save_workspace

    refuse_overwrite(path, force)
    carried = None if tool is None else get_tool(tool)
    pairs, note = _srdf_pairs(srdf, get_robot(robot)) if srdf is not None else ((), "")
    # the templates place their boxes for the UR5e's reach; another robot stands in the same cell
    workspace = dataclasses.replace(make_workspace(template, seed, name=name or path.stem, mount=mount), robot=robot,
                                    tool=carried, allowed_collisions=pairs)
    CollisionChecker(workspace).close()  # rejects a box cutting into the base
    save_workspace(workspace, path)
    tasks = f", {len(workspace.tasks)} task regions" if workspace.tasks else ""
    carries = f", tool {carried.name}" if carried is not None else ""
    console.print(f"wrote {path} ({template}, seed {seed}, {len(workspace.obstacles)} obstacles{tasks}{carries})")
    if note:
        console.print(f"note: {note}")


@app.command("import")
def import_(
    scene: Annotated[Path, typer.Argument(help="MoveIt planning scene YAML (moveit_msgs/PlanningScene).")],
    out: Annotated[Path, typer.Option("--out", help="Where to write the workspace YAML.")],
    robot: Annotated[str, typer.Option("--robot", help="ur5e, ur5, or a URDF file (docs/robot.md, \"Robots\").")],
    base: Annotated[str, typer.Option("--base", help="x,y,z[,qx,qy,qz,qw]: the robot's base frame in the scene's planning frame [m].")],
    request: Annotated[Path | None, typer.Option("--request", help="MoveIt motion plan request YAML: its start state and joint goal.")] = None,
    problem: Annotated[Path | None, typer.Option("--problem", help="With --request: write the query here as a problem file (kgp-problem/1).")] = None,
    name: Annotated[str | None, typer.Option("--name", help="Workspace name (default: the --out file's stem).")] = None,
    tool: Annotated[str | None, typer.Option("--tool", help="The tool on the flange (a shipped name or a tool file, as for kgp workspace new) instead of the objects attached to tool0 or wrist_3_link.")] = None,
    srdf: SrdfOption = None,
    force: Force = False,
) -> None:
    """Import a MoveIt planning scene's boxes, cylinders and spheres into the robot's base frame; objects attached
    to the tool links become the tool, the allowed collision matrix (and an SRDF's disable_collisions) pairs not checked."""
    from kgp.collision import CollisionChecker
    from kgp.errors import InputError
    from kgp.files.atomic import staged_outputs
    from kgp.moveit import import_scene, sanitized
    from kgp.world.obstacles import check_name
    from kgp.world.problem import Problem, save_problem
    from kgp.world.workspace import save_workspace

    if problem is not None and request is None:
        raise InputError("--problem writes the request's start and goal; give --request too")
    check_outputs({"--out": out, "--problem": problem}, force)  # both, before either is written
    if name is not None:
        check_name(name, "--name")
    imported = import_scene(scene, robot, base, name or sanitized(out.stem, set()), request, tool, srdf)
    workspace = imported.workspace
    with CollisionChecker(workspace) as checker:  # refuses an obstacle cutting into the base
        notes = [f"the {label} is in collision ({', '.join(sorted({f'{a}-{b}' for a, b, _ in checker.contacts(q)}))})"
                 for label, q in (("start", imported.start), ("goal", imported.goal))
                 if q is not None and checker.robot.within_limits(q) and not checker.is_valid(q)]
    posed = None
    if problem is not None:
        posed = Problem(sanitized(problem.stem, set()), workspace, imported.start, imported.goal,
                        workspace_path=str(out.absolute()))  # refuses a start or goal outside the limits
    with staged_outputs([out] + ([problem] if posed is not None else [])) as staged:  # both or neither
        save_workspace(workspace, staged[0])  # beside --out: relative paths come out the same
        if posed is not None:
            save_problem(posed, staged[1])
    kinds = ", ".join(f"{sum(o.shape == k for o in workspace.obstacles)} {k}" for k in ("box", "cylinder", "sphere"))
    carries = f", tool {workspace.tool.name}" if workspace.tool is not None else ""
    allowed = f", {len(workspace.allowed_collisions)} allowed pairs" if workspace.allowed_collisions else ""
    console.print(f"wrote {out} ({len(workspace.obstacles)} obstacles: {kinds}{carries}{allowed})")
    if posed is not None:
        console.print(f"wrote {problem}")
    for note in notes:
        console.print(f"note: {note}; kgp plan will refuse it")
    for note in imported.notes:
        console.print(f"note: {note}")


@app.command("check")
def check(
    paths: Annotated[list[Path], typer.Argument(help="Workspace YAML files.")],
    samples: Annotated[int, typer.Option("--samples", min=10, help="Uniform configurations sampled per workspace.")] = 2000,
    pairs: Annotated[int, typer.Option("--pairs", min=0, help="Random valid start/goal pairs tried per workspace.")] = 200,
    seed: Seed = 0,
) -> None:
    """Validate workspaces and print how much of the joint space is free."""
    from kgp.collision import CollisionChecker, workspace_stats
    from kgp.world.workspace import load_workspace

    table = Rows("workspaces", ("file", "name", "obstacles", "free", "non-trivial pairs"), left=(0, 1))
    for path in paths:
        workspace = load_workspace(path)
        with CollisionChecker(workspace) as checker:
            stats = workspace_stats(checker, np.random.default_rng(seed), samples, pairs)
        table.add_row(
            str(path), workspace.name, str(len(workspace.obstacles)), f"{stats.free_fraction:.1%}",
            "-" if stats.pairs == 0 else f"{stats.nontrivial_fraction:.1%} of {stats.pairs}",
        )
    print_rows(table)


@app.command("show")
def show(
    path: Annotated[Path, typer.Argument(help="Workspace YAML file.")],
    out: Annotated[Path, typer.Option("--out", help="PNG to write.")] = Path("scene.png"),
    config: Annotated[str | None, typer.Option("--config", help="Robot configuration q1,...,q6 [rad] (default: the start, else zeros).")] = None,
    goal: Annotated[str | None, typer.Option("--goal", help="A goal q1,...,q6 [rad], drawn as a ghost.")] = None,
    problem: Annotated[Path | None, typer.Option("--problem", help="A problem file (kgp-problem/1): its start and goal drawn as ghosts.")] = None,
    path_file: Annotated[Path | None, typer.Option("--path", help="A path JSON (kgp plan --out): its start and goal as ghosts, the flange's trace.")] = None,
    view: Annotated[str, typer.Option("--view", help="auto (the side that hides the least of the robot), front (at the work from behind the robot), side, top or iso.")] = "auto",
    size: Annotated[str | None, typer.Option("--size", help="WIDTHxHEIGHT [px], e.g. 800x600 (instead of --width/--height).")] = None,
    degrees: Annotated[bool, typer.Option("--degrees", help="--config and --goal are in degrees.")] = False,
    width: Annotated[int, typer.Option("--width", min=16, max=4096)] = 640,
    height: Annotated[int, typer.Option("--height", min=16, max=4096)] = 480,
    force: Force = False,
) -> None:
    """Render the workspace with the robot to a PNG (offscreen), the camera fitted to the robot's reach and the scene;
    obstacles between the camera and the robot are drawn translucent."""
    from kgp.collision import CollisionChecker
    from kgp.pictures.camera import check_view, parse_size
    from kgp.pictures.render import render_scene
    from kgp.world.workspace import load_workspace

    workspace = load_workspace(path)
    check_view(view)
    width, height = parse_size(size) if size is not None else (width, height)
    start, end, states = _shown_query(workspace, goal, problem, path_file, degrees)
    robot = _robot_of(workspace)
    q = robot.validate(parse_configuration(config, degrees, "--config"), "--config") if config is not None else start
    q = np.zeros(robot.dof) if q is None else q
    refuse_overwrite(out, force)
    render_scene(workspace, out, q=q, width=width, height=height, view=view, start=start, goal=end, states=states)
    with CollisionChecker(workspace) as checker:
        touching = checker.contacts(q)
    note = "" if not touching else f" (in collision: {', '.join(sorted({f'{a}-{b}' for a, b, _ in touching}))})"
    console.print(f"wrote {out}{note}")


def _robot_of(workspace):
    from kgp.robot import get_robot

    return get_robot(workspace.robot)


def _shown_query(workspace, goal: str | None, problem: Path | None, path_file: Path | None, degrees: bool):
    """(start, goal, path states) to draw [rad], each None where not given; one source of the start and goal only."""
    from kgp.errors import InputError

    given = [name for name, value in (("--goal", goal), ("--problem", problem), ("--path", path_file)) if value is not None]
    if len(given) > 1:
        raise InputError(f"give one of --goal, --problem and --path, not {' and '.join(given)}")
    robot = _robot_of(workspace)
    if goal is not None:
        return None, robot.validate(parse_configuration(goal, degrees, "--goal"), "--goal"), None
    if problem is not None:
        from kgp.world.problem import load_problem

        posed = load_problem(problem)
        return posed.start, posed.goal, None
    if path_file is not None:
        from kgp.planner.pathfile import read_path, robot_waypoints

        states = robot_waypoints(read_path(path_file)["waypoints"], robot, path_file)
        if not len(states):
            raise InputError(f"{path_file}: the path has no waypoints (a failed plan); nothing to draw")
        return states[0], states[-1], states
    return None, None, None
