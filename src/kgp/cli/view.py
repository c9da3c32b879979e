"""``kgp view``: the workspace and a motion in the browser, served on 127.0.0.1 (the ``view`` extra)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from kgp.cli._common import Port, serve_viewer

#: The viewer's port unless --port says otherwise.
DEFAULT_PORT = 8080


def view(
    workspace: Annotated[Path, typer.Argument(help="Workspace YAML.")],
    motion: Annotated[Path | None, typer.Argument(help="A path JSON (kgp plan --out) or a trajectory CSV (kgp trajectory) to play.")] = None,
    port: Port = DEFAULT_PORT,
    seconds: Annotated[float | None, typer.Option("--seconds", min=0.1, max=1e7, help="Stop serving after this long [s] (default: until Ctrl-C).")] = None,
) -> None:
    """Serve a page showing the obstacles, the robot's collision capsules, the start and goal as ghosts and the motion
    with a time slider and each waypoint's clearance; prints its URL. Ctrl-C stops it."""
    from kgp.viewer.scene import load_motion
    from kgp.world.workspace import load_workspace

    scene = load_workspace(workspace)
    played = None if motion is None else load_motion(motion, scene)
    serve_viewer(scene, played, port, seconds)
