"""A workspace file with its worker's arm and the arm's motion, as the commands load them."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

from kgp.errors import InputError
from kgp.human.motion import HumanMotion, read_motion_csv
from kgp.human.synthesis import default_arm
from kgp.world.workspace import Workspace, load_workspace


def with_arm(workspace: str | os.PathLike) -> Workspace:
    """A workspace file with its worker's arm: its ``human:`` section, else :func:`kgp.human.synthesis.default_arm`."""
    loaded = load_workspace(workspace)
    return loaded if loaded.human is not None else replace(loaded, human=default_arm(loaded))


def load_scene_with_arm(workspace: str | os.PathLike,
                        motion: str | os.PathLike | None = None) -> tuple[Workspace, HumanMotion, Path]:
    """A workspace file with its worker's arm, and the arm's motion.

    The arm is the file's ``human:`` section, or :func:`kgp.human.synthesis.default_arm` where
    it has none; the motion is read from ``motion`` (a CSV path) or the section's ``motion:`` file.

    Returns:
        (workspace with ``human`` set, :class:`HumanMotion`, the motion file's path).
    """
    loaded = load_workspace(workspace)
    motion_path = motion
    if motion_path is None:
        if loaded.human is None or loaded.human.motion is None:
            raise InputError(f"give --motion MOTION.csv: {workspace} has no human.motion")
        motion_path = loaded.human.motion
    if loaded.human is None:
        loaded = replace(loaded, human=default_arm(loaded))
    return loaded, read_motion_csv(motion_path), Path(motion_path)
