"""A GIF of one episode: the robot, the worker's arm, and the executed flange trace."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from kgp.human import HumanMotion, add_arm, set_arm_pose
from kgp.pictures.render import SceneRenderer, save_gif
from kgp.robot import get_robot
from kgp.simulate.episode import EpisodeResult
from kgp.world.workspace import Workspace

#: Trace colours: the first plan, re-planned stretches, ticks with a contact.
FIRST_PLAN_RGBA = (0.1, 0.75, 0.2, 1.0)
REPLANNED_RGBA = (0.95, 0.55, 0.05, 1.0)
CONTACT_RGBA = (0.9, 0.1, 0.1, 1.0)
ARM_RGBA = (0.93, 0.72, 0.58, 1.0)


def render_episode(workspace: Workspace, motion: HumanMotion, result: EpisodeResult, out: str | os.PathLike,
                   fps: float = 10.0, max_frames: int = 300, width: int = 480, height: int = 360) -> Path:
    """Write a GIF of ``result``: one frame every ``1 / fps`` s of simulated time, at most ``max_frames``.

    The whole executed flange trace is drawn from the first frame: green
    where the robot followed its first plan, orange on re-planned stretches,
    red where it touched the arm.
    """
    if workspace.human is None:
        raise ValueError("rendering an episode needs the workspace's human arm")
    times = np.asarray(result.times)
    trace = get_robot(workspace.robot).tool_positions(result.configurations, workspace.base)
    duration = float(times[-1] - times[0])
    count = min(max_frames, int(np.floor(duration * fps + 1e-9)) + 1)
    picks = np.unique(np.searchsorted(times, times[0] + np.arange(count) / fps - 1e-9).clip(0, len(times) - 1))
    from kgp.pictures.camera import frame_camera, robot_points

    every = max(1, len(picks) // 12)  # the camera frames the robot, its trace and the worker's arm over the episode
    seen = [robot_points(workspace, result.configurations[picks[::every]]), trace[:: max(1, len(trace) // 40)]]
    seen += [np.asarray(motion.at(times[i])).reshape(-1, 3) for i in picks[::every]]
    camera = frame_camera(workspace, np.concatenate(seen), "auto", width / height)
    with SceneRenderer(workspace, width, height, camera=camera) as renderer:
        for mask, rgba in ((result.plan_ids == 0, FIRST_PLAN_RGBA), (result.plan_ids > 0, REPLANNED_RGBA),
                           (result.contact_ticks, CONTACT_RGBA)):
            if np.any(mask):
                renderer.add_trace(trace[mask], rgba=rgba, radius=0.008 if rgba is not CONTACT_RGBA else 0.012)
        bodies = add_arm(renderer.client, workspace.human, rgba=ARM_RGBA, collision=False)
        frames = []
        for index in picks:
            set_arm_pose(renderer.client, bodies, motion.at(times[index]))
            frames.append(renderer.frame(result.configurations[index]))
    save_gif(frames, out, fps=fps)
    return Path(out)
