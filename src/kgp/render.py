"""Offscreen pictures of a workspace and the robot (pybullet's TinyRenderer, headless)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from kgp._io import atomic_path
from kgp._quiet import import_pybullet
from kgp.backends.bullet import add_obstacle, load_robot
from kgp.robot import get_robot
from kgp.workspace import Workspace

#: Obstacle colours, cycled in obstacle order; the first (the table) is wood.
PALETTE = (
    (0.62, 0.48, 0.33, 1.0),
    (0.35, 0.38, 0.42, 1.0),
    (0.12, 0.12, 0.14, 1.0),
    (0.85, 0.55, 0.15, 1.0),
    (0.25, 0.55, 0.35, 1.0),
    (0.55, 0.3, 0.6, 1.0),
)


class SceneRenderer:
    """Renders frames of one workspace with the robot at given configurations.

    Args:
        workspace: the scene.
        width, height: image size [px].
        distance, yaw, pitch: camera orbit around the scene centre [m], [deg], [deg].
    """

    def __init__(self, workspace: Workspace, width: int = 640, height: int = 480, distance: float = 2.4,
                 yaw: float = -125.0, pitch: float = -38.0) -> None:
        self._p = import_pybullet()
        self.workspace = workspace
        self.width, self.height = int(width), int(height)
        self._client = self._p.connect(self._p.DIRECT)
        self._robot = load_robot(self._client, get_robot(workspace.robot), workspace.base)
        for index, box in enumerate(workspace.obstacles):
            add_obstacle(self._client, box, rgba=PALETTE[index % len(PALETTE)])
        target = np.asarray(workspace.base) + np.array([0.2, 0.0, 0.25])
        self._view = self._p.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=target.tolist(), distance=distance, yaw=yaw, pitch=pitch, roll=0.0, upAxisIndex=2,
            physicsClientId=self._client,
        )
        self._projection = self._p.computeProjectionMatrixFOV(
            fov=45.0, aspect=self.width / self.height, nearVal=0.05, farVal=10.0, physicsClientId=self._client
        )
        self._markers: list[int] = []

    def close(self) -> None:
        if self._client is not None:
            self._p.disconnect(physicsClientId=self._client)
            self._client = None

    def __enter__(self) -> "SceneRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def client(self) -> int:
        """The pybullet client id, for adding bodies (e.g. :func:`kgp.human.add_arm`) to the scene."""
        return self._client

    def set_configuration(self, q) -> None:
        self._p.resetJointStatesMultiDof(self._robot, list(range(6)), [[float(v)] for v in q], physicsClientId=self._client)

    def add_trace(self, points: np.ndarray, rgba=(0.1, 0.75, 0.2, 1.0), radius: float = 0.008, every: int = 1) -> None:
        """Draw small spheres at ``points`` [m] (N, 3), e.g. an end-effector path."""
        shape = self._p.createVisualShape(self._p.GEOM_SPHERE, radius=radius, rgbaColor=list(rgba), physicsClientId=self._client)
        for point in np.asarray(points)[::every]:
            self._markers.append(
                self._p.createMultiBody(baseMass=0, baseVisualShapeIndex=shape, basePosition=point.tolist(), physicsClientId=self._client)
            )

    def frame(self, q=None) -> np.ndarray:
        """An RGB image (H, W, 3) uint8 with the robot at ``q`` [rad] (or where it stands)."""
        if q is not None:
            self.set_configuration(q)
        _, _, rgba, _, _ = self._p.getCameraImage(
            self.width, self.height, viewMatrix=self._view, projectionMatrix=self._projection,
            renderer=self._p.ER_TINY_RENDERER, physicsClientId=self._client,
        )
        return np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)[..., :3]


def save_png(image: np.ndarray, path: str | os.PathLike) -> None:
    from PIL import Image

    with atomic_path(path) as tmp:
        Image.fromarray(image).save(tmp, format="PNG")


def save_gif(frames: list[np.ndarray], path: str | os.PathLike, fps: float = 15.0) -> None:
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    with atomic_path(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)


def render_scene(workspace: Workspace, path: str | os.PathLike, q=None, width: int = 640, height: int = 480) -> Path:
    """Write a PNG of ``workspace`` with the robot at ``q`` (default all zeros)."""
    with SceneRenderer(workspace, width, height) as renderer:
        image = renderer.frame(np.zeros(6) if q is None else q)
    save_png(image, path)
    return Path(path)


def render_path(workspace: Workspace, path_states: np.ndarray, out: str | os.PathLike, frames: int = 60,
                width: int = 480, height: int = 360, fps: float = 15.0) -> Path:
    """Write a GIF of the robot moving along ``path_states`` (N, 6) with its flange trace drawn."""
    states = np.asarray(path_states, dtype=float)
    from kgp.metrics import densify

    dense = densify(states, 0.01)
    trace = get_robot(workspace.robot).tool_positions(dense, workspace.base)
    picks = np.linspace(0, len(dense) - 1, min(frames, len(dense))).round().astype(int)
    with SceneRenderer(workspace, width, height, distance=2.9) as renderer:  # room for the flange trace
        renderer.add_trace(trace, every=max(1, len(trace) // 150))
        images = [renderer.frame(dense[i]) for i in picks]
    save_gif(images, out, fps=fps)
    return Path(out)
