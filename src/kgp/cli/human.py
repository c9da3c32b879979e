"""``kgp human``: synthesise and render a human worker's arm motion."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from kgp.cli._common import Force, Seed, console, parse_configuration, refuse_overwrite

app = typer.Typer(rich_markup_mode=None, help="Human worker's arm: synthesise motions (CSV) and render them.", no_args_is_help=True)

WorkspaceOption = Annotated[Path, typer.Option("--workspace", "-w", help="Workspace YAML (its human: section, if any, gives the arm).")]
#: The robot's usual "home" pose, upright, for pictures of the arm around it [rad].
HOME = (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)


@app.command("new")
def new(
    workspace: WorkspaceOption,
    out: Annotated[Path, typer.Option("--out", help="Motion CSV to write.")],
    seed: Seed = 0,
    duration: Annotated[float, typer.Option("--duration", min=0.1, max=86400.0, help="Length of the motion [s].")] = 60.0,
    rate: Annotated[float, typer.Option("--rate", min=30.0, max=1000.0, help="Samples per second [Hz].")] = 30.0,
    force: Force = False,
) -> None:
    """Synthesise a worker's arm motion: minimum-jerk reaches over the table and into the robot's space."""
    from kgp.errors import MotionError
    from kgp.human import default_arm, synthesize_motion, write_motion_csv
    from kgp.human.motion import MAX_MOTION_SAMPLES
    from kgp.world.workspace import load_workspace

    cell = load_workspace(workspace)
    refuse_overwrite(out, force)
    if duration * rate >= MAX_MOTION_SAMPLES:  # a file kgp could not read back
        raise MotionError(f"--duration x --rate is {duration * rate:.0f} samples; a motion holds at most {MAX_MOTION_SAMPLES}")
    arm = cell.human if cell.human is not None else default_arm(cell)
    motion = synthesize_motion(cell, arm, seed, duration=duration, rate=rate)
    write_motion_csv(motion, out)
    hand = motion.joints[:, 3]
    near = float(np.mean(np.linalg.norm(hand[:, :2] - np.asarray(cell.base)[:2], axis=1) < 0.35))
    where = "from the workspace" if cell.human is not None else "default worker"
    console.print(
        f"wrote {out} ({motion.duration:.1f} s at {rate:g} Hz, {len(motion)} samples, seed {seed}); "
        f"shoulder at {list(arm.shoulder)} ({where}); hand within 0.35 m of the robot's axis {near:.0%} of the time"
    )


@app.command("show")
def show(
    workspace: WorkspaceOption,
    motion_path: Annotated[Path | None, typer.Argument(help="Motion CSV (default: the workspace's human.motion).")] = None,
    out: Annotated[Path, typer.Option("--out", help="GIF to write.")] = Path("arm.gif"),
    robot_config: Annotated[str | None, typer.Option("--robot-config", help="Robot configuration q1,...,q6 [rad] (default: upright home).")] = None,
    degrees: Annotated[bool, typer.Option("--degrees", help="--robot-config is in degrees.")] = False,
    fps: Annotated[float, typer.Option("--fps", min=1.0, max=60.0, help="GIF frames per second of motion time.")] = 10.0,
    max_frames: Annotated[int, typer.Option("--max-frames", min=1, help="At most this many frames (the GIF then shows the motion's start).")] = 300,
    width: Annotated[int, typer.Option("--width", min=16, max=4096)] = 480,
    height: Annotated[int, typer.Option("--height", min=16, max=4096)] = 360,
    force: Force = False,
) -> None:
    """Render the robot (at a fixed configuration) and the arm moving, as a GIF."""
    from kgp.errors import InputError
    from kgp.human import add_arm, default_arm, read_motion_csv, set_arm_pose
    from kgp.pictures.render import SceneRenderer, save_gif
    from kgp.robot import get_robot
    from kgp.world.workspace import load_workspace

    cell = load_workspace(workspace)
    if motion_path is None:
        if cell.human is None or cell.human.motion is None:
            raise InputError(f"give a motion CSV: {workspace} has no human.motion")
        motion_path = Path(cell.human.motion)
    motion = read_motion_csv(motion_path)
    q = np.asarray(HOME) if robot_config is None else get_robot(cell.robot).validate(
        parse_configuration(robot_config, degrees, "--robot-config"), "--robot-config"
    )
    refuse_overwrite(out, force)
    arm = _arm_of(motion, cell.human if cell.human is not None else default_arm(cell))
    count = int(math.floor(motion.duration * fps + 1e-9)) + 1
    shown = min(count, max_frames)
    times = motion.start + np.arange(shown) / fps
    with SceneRenderer(cell, width, height) as renderer:
        renderer.add_trace(motion.joints[:, 3], rgba=(0.85, 0.25, 0.2, 1.0), radius=0.006, every=max(1, len(motion) // 150))
        bodies = add_arm(renderer.client, arm, rgba=(0.93, 0.72, 0.58, 1.0), collision=False)
        renderer.set_configuration(q)
        frames = []
        for joints in motion.at(times):
            set_arm_pose(renderer.client, bodies, joints)
            frames.append(renderer.frame())
    save_gif(frames, out, fps=fps)
    note = "" if shown == count else f"; the first {(shown - 1) / fps:.1f} s of {motion.duration:.1f} s (raise --max-frames for more)"
    console.print(f"wrote {out} ({shown} frames at {fps:g} fps{note})")


def _arm_of(motion, arm):
    """The capsules to draw: the recording's own segment lengths (median), the arm's radii."""
    from dataclasses import replace

    from kgp.errors import WorkspaceError
    from kgp.human import segment_lengths

    lengths = np.median(segment_lengths(motion.joints), axis=0)
    try:
        return replace(arm, shoulder=tuple(motion.joints[0, 0]), upper_arm=float(lengths[0]), forearm=float(lengths[1]),
                       hand=float(lengths[2]), motion=None)
    except WorkspaceError:  # implausible recorded lengths: draw the arm's own
        return arm
