"""Offscreen pictures of a workspace and the robot (pybullet's TinyRenderer, headless)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from kgp.backends.bullet import add_obstacle, load_robot
from kgp.backends.model import collision_model
from kgp.backends.quiet import import_pybullet
from kgp.files.atomic import atomic_path
from kgp.robot import get_robot
from kgp.world.workspace import Workspace

#: Obstacle colours, cycled in obstacle order; the first (the table) is wood.
PALETTE = (
    (0.62, 0.48, 0.33, 1.0),
    (0.35, 0.38, 0.42, 1.0),
    (0.12, 0.12, 0.14, 1.0),
    (0.85, 0.55, 0.15, 1.0),
    (0.25, 0.55, 0.35, 1.0),
    (0.55, 0.3, 0.6, 1.0),
)


#: Ghosts of the start and the goal, and the planned path's flange trace.
START_RGBA = (0.0, 0.75, 0.82, 1.0)
GOAL_RGBA = (0.96, 0.84, 0.0, 1.0)
TRACE_RGBA = (0.85, 0.15, 0.75, 1.0)
#: How much of a translucent layer shows over what it hides: the ghosts, and the obstacles cut away (between the
#: camera and the robot).
GHOST_ALPHA = 0.55
CUT_ALPHA = 0.22
#: Where a hidden body waits while a layer is rendered without it [m].
_AWAY = (0.0, 0.0, -1.0e4)


class SceneRenderer:
    """Renders frames of one workspace with the robot at given configurations.

    pybullet's TinyRenderer draws no transparency, so a translucent body (a ghost, an obstacle cut away) is drawn by
    rendering the frame with and without it and blending the two.

    Args:
        workspace: the scene.
        width, height: image size [px].
        distance, yaw, pitch: camera orbit around the scene centre [m], [deg], [deg] (the fixed camera of older
            pictures; ignored with ``camera``).
        camera: a :class:`kgp.pictures.camera.Camera` (:func:`kgp.pictures.camera.frame_camera` fits one to the scene).
        cut_away: names of obstacles drawn translucent (those that hide the robot from ``camera``).
    """

    def __init__(self, workspace: Workspace, width: int = 640, height: int = 480, distance: float = 2.4,
                 yaw: float = -125.0, pitch: float = -38.0, camera=None, cut_away=()) -> None:
        self._p = import_pybullet()
        self.workspace = workspace
        self.width, self.height = int(width), int(height)
        self._client = self._p.connect(self._p.DIRECT)
        self._urdf = collision_model(workspace, get_robot(workspace.robot)).urdf  # the tool drawn with the arm
        self._robot = load_robot(self._client, get_robot(workspace.robot), workspace.base, self._urdf)
        self._layers: list[tuple[float, list[tuple[int, list, list]]]] = []
        cut = []
        for index, box in enumerate(workspace.obstacles):
            body = add_obstacle(self._client, box, rgba=PALETTE[index % len(PALETTE)])
            if box.name in set(cut_away):
                cut.append(body)
        if cut:
            self._add_layer(CUT_ALPHA, cut)
        if camera is None:
            target = np.asarray(workspace.base) + np.array([0.2, 0.0, 0.25])
            self._view = self._p.computeViewMatrixFromYawPitchRoll(
                cameraTargetPosition=target.tolist(), distance=distance, yaw=yaw, pitch=pitch, roll=0.0, upAxisIndex=2,
                physicsClientId=self._client,
            )
            near, far, fov = 0.05, 10.0, 45.0
        else:
            self._view = self._p.computeViewMatrix(list(camera.eye), list(camera.target), list(camera.up),
                                                   physicsClientId=self._client)
            near, far, fov = camera.near, camera.far, camera.fov
        self._projection = self._p.computeProjectionMatrixFOV(
            fov=fov, aspect=self.width / self.height, nearVal=near, farVal=far, physicsClientId=self._client
        )
        self._markers: list[int] = []

    def _add_layer(self, alpha: float, bodies: list[int]) -> None:
        poses = [self._p.getBasePositionAndOrientation(b, physicsClientId=self._client) for b in bodies]
        self._layers.append((alpha, [(b, list(pos), list(orn)) for b, (pos, orn) in zip(bodies, poses)]))

    def add_ghost(self, q, rgba) -> int:
        """A translucent copy of the robot at ``q`` [rad] in colour ``rgba`` (the start or goal of a query)."""
        robot = load_robot(self._client, get_robot(self.workspace.robot), self.workspace.base, self._urdf)
        for link in range(-1, self._p.getNumJoints(robot, physicsClientId=self._client)):
            self._p.changeVisualShape(robot, link, rgbaColor=list(rgba), physicsClientId=self._client)
        self._p.resetJointStatesMultiDof(robot, list(range(6)), [[float(v)] for v in q], physicsClientId=self._client)
        self._add_layer(GHOST_ALPHA, [robot])
        return robot

    def close(self) -> None:
        if self._client is not None:
            self._p.disconnect(physicsClientId=self._client)
            self._client = None

    def __enter__(self) -> SceneRenderer:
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

    def _render(self) -> tuple[np.ndarray, np.ndarray]:
        """The frame's RGB (H, W, 3) float and its depth buffer (H, W) (nearer is smaller)."""
        _, _, rgba, depth, _ = self._p.getCameraImage(
            self.width, self.height, viewMatrix=self._view, projectionMatrix=self._projection,
            renderer=self._p.ER_TINY_RENDERER, physicsClientId=self._client,
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)[..., :3].astype(np.float32)
        return rgb, np.asarray(depth, dtype=np.float32).reshape(self.height, self.width)

    def _show(self, layer, shown: bool) -> None:
        for body, position, orientation in layer:
            self._p.resetBasePositionAndOrientation(body, position if shown else list(_AWAY), orientation,
                                                    physicsClientId=self._client)

    def frame(self, q=None) -> np.ndarray:
        """An RGB image (H, W, 3) uint8 with the robot at ``q`` [rad] (or where it stands)."""
        if q is not None:
            self.set_configuration(q)
        if not self._layers:
            return self._render()[0].astype(np.uint8)
        for _, layer in self._layers:
            self._show(layer, False)
        behind, behind_depth = self._render()
        image = behind.copy()
        for alpha, layer in self._layers:  # each translucent layer over the opaque scene, where it is in front
            self._show(layer, True)
            rgb, depth = self._render()
            in_front = (depth < behind_depth - 1e-6)[..., None]  # not where it coincides with the robot (a ghost's base)
            image += alpha * in_front * (rgb - behind)
            self._show(layer, False)
        for _, layer in self._layers:
            self._show(layer, True)
        return np.clip(image, 0, 255).round().astype(np.uint8)


def save_png(image: np.ndarray, path: str | os.PathLike) -> None:
    from PIL import Image

    with atomic_path(path) as tmp:
        Image.fromarray(image).save(tmp, format="PNG")


def save_gif(frames: list[np.ndarray], path: str | os.PathLike, fps: float = 15.0) -> None:
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    with atomic_path(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)


def framed(workspace: Workspace, width: int, height: int, view: str = "auto", poses=(), ghosts=(), trace=None) -> SceneRenderer:
    """A renderer whose camera frames the robot at ``poses`` (C, 6) [rad] (where it will be drawn), the ghosts
    ((q, rgba) pairs) and the flange ``trace`` [m] (N, 3), with the obstacles that hide them drawn translucent;
    the ghosts and the trace are added. :data:`kgp.pictures.camera.VIEWS` names the views."""
    from kgp.pictures.camera import crossings, frame_camera, robot_points

    configurations = [np.asarray(q, dtype=float) for q in poses] + [np.asarray(q, dtype=float) for q, _ in ghosts]
    points = robot_points(workspace, np.array(configurations if configurations else [np.zeros(6)]))
    seen = points if trace is None or not len(trace) else np.concatenate([points, np.asarray(trace)[:: max(1, len(trace) // 40)]])
    camera = frame_camera(workspace, seen, view, width / height)
    hiding = crossings(workspace, np.asarray(camera.eye), points).any(axis=1)
    renderer = SceneRenderer(workspace, width, height, camera=camera,
                             cut_away=[o.name for o, hides in zip(workspace.obstacles, hiding) if hides])
    for q, rgba in ghosts:
        renderer.add_ghost(q, rgba)
    if trace is not None and len(trace):
        renderer.add_trace(np.asarray(trace), rgba=TRACE_RGBA, radius=0.007, every=max(1, len(trace) // 150))
    return renderer


def flange_trace(workspace: Workspace, states) -> tuple[np.ndarray, np.ndarray]:
    """The path ``states`` (N, 6) [rad] densified (0.01 rad) and its flange positions [m] (M, 3)."""
    from kgp.robot.metrics import densify

    dense = densify(np.asarray(states, dtype=float), 0.01)
    return dense, get_robot(workspace.robot).tool_positions(dense, workspace.base)


def render_scene(workspace: Workspace, path: str | os.PathLike, q=None, width: int = 640, height: int = 480,
                 view: str = "auto", start=None, goal=None, states=None) -> Path:
    """Write a PNG of ``workspace`` with the robot at ``q`` (default: ``start``, else all zeros) [rad], ghosts at
    ``start`` and ``goal`` [rad] (either may be None) and the flange trace of the path ``states`` (N, 6) [rad]."""
    q = np.asarray(q if q is not None else (start if start is not None else np.zeros(6)), dtype=float)
    ghosts = [(np.asarray(g, dtype=float), rgba) for g, rgba in ((start, START_RGBA), (goal, GOAL_RGBA))
              if g is not None and not np.allclose(g, q)]
    trace = None if states is None or len(states) < 2 else flange_trace(workspace, states)[1]
    with framed(workspace, width, height, view, [q], ghosts, trace) as renderer:
        image = renderer.frame(q)
    save_png(image, path)
    return Path(path)


def render_path(workspace: Workspace, path_states: np.ndarray, out: str | os.PathLike, frames: int = 60,
                width: int = 480, height: int = 360, fps: float = 15.0, view: str = "auto") -> Path:
    """Write a GIF of the robot moving along ``path_states`` (N, 6), its flange trace drawn, the start and goal as ghosts."""
    dense, trace = flange_trace(workspace, path_states)
    picks = np.linspace(0, len(dense) - 1, min(frames, len(dense))).round().astype(int)
    ghosts = [(dense[0], START_RGBA), (dense[-1], GOAL_RGBA)]
    with framed(workspace, width, height, view, dense[picks[:: max(1, len(picks) // 12)]], ghosts, trace) as renderer:
        images = [renderer.frame(dense[i]) for i in picks]
    save_gif(images, out, fps=fps)
    return Path(out)
