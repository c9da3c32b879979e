"""The page ``kgp view`` serves on 127.0.0.1: viser (the ``view`` extra), its client bundled in its wheel (no asset
from the internet). The scene: the obstacles, the robot's collision capsules, start and goal ghosts, the flange's
trace with each waypoint coloured by its clearance; a time slider and a play box animate the motion."""

from __future__ import annotations

import contextlib
import errno
import io
import logging
import socket
import time

import numpy as np

from kgp.errors import ViewerError
from kgp.viewer.scene import RobotShapes, ViewMotion, capsule_mesh, clearances
from kgp.world.workspace import Workspace

log = logging.getLogger(__name__)

HOST = "127.0.0.1"
#: Colours (0-255): the robot, the start and goal ghosts, the trace, the obstacles (cycled, the first wood).
ROBOT_RGB = (40, 110, 235)
BASE_RGB = (60, 60, 70)
START_RGB = (0, 190, 210)
GOAL_RGB = (245, 215, 0)
TRACE_RGB = (215, 40, 190)
OBSTACLE_RGB = ((158, 122, 84), (89, 97, 107), (40, 40, 46), (217, 140, 38), (64, 140, 89), (140, 77, 153))
GHOST_OPACITY = 0.35
#: A waypoint's colour by its clearance [m]: red under the first, amber under the second, green beyond.
CLEARANCE_BANDS = (0.005, 0.02)
#: Frames a second of the animation.
FPS = 30.0


def check_port(port: int) -> None:
    """Refuse a port another program holds on 127.0.0.1 (viser itself would quietly take the next one)."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        probe.bind((HOST, port))
    except OSError as exc:
        what = "is in use" if exc.errno == errno.EADDRINUSE else f"cannot be opened ({exc.strerror})"
        raise ViewerError(f"port {port} on {HOST} {what}; give another with --port") from None
    finally:
        probe.close()


def import_viser():
    try:
        import viser
    except ImportError:
        raise ViewerError("kgp view needs the viewer extra: pip install 'kgp[view]'") from None
    return viser


def _band(distance: float) -> tuple[int, int, int]:
    if distance < CLEARANCE_BANDS[0]:
        return (230, 30, 30)
    return (240, 170, 20) if distance < CLEARANCE_BANDS[1] else (40, 190, 70)


def _add_obstacles(scene, workspace: Workspace) -> None:
    from kgp.viewer.scene import z_to

    for k, obstacle in enumerate(workspace.obstacles):
        rgb, name = OBSTACLE_RGB[k % len(OBSTACLE_RGB)], f"/obstacles/{obstacle.name}"
        wxyz = _wxyz(obstacle.rotation)
        if obstacle.shape == "box":
            scene.add_box(name, color=rgb, dimensions=tuple(obstacle.size), wxyz=wxyz, position=tuple(obstacle.center))
        elif obstacle.shape == "cylinder":
            scene.add_mesh_simple(name, *_cylinder(obstacle.radius, obstacle.length), color=rgb,
                                  wxyz=z_to(obstacle.axis), position=tuple(obstacle.center))
        else:
            scene.add_icosphere(name, radius=obstacle.radius, color=rgb, position=tuple(obstacle.center))


def _cylinder(radius: float, length: float, sides: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A closed cylinder along z, centred at the origin: vertices (V, 3), triangles (F, 3)."""
    turn = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = np.stack([radius * np.cos(turn), radius * np.sin(turn)], axis=1)
    vertices = np.concatenate([np.c_[ring, np.full(sides, -length / 2)], np.c_[ring, np.full(sides, length / 2)],
                               [[0, 0, -length / 2], [0, 0, length / 2]]])
    faces = []
    for j in range(sides):
        a, b = j, (j + 1) % sides
        faces += [(a, b, b + sides), (a, b + sides, a + sides), (2 * sides, b, a), (2 * sides + 1, a + sides, b + sides)]
    return vertices, np.array(faces, dtype=np.int32)


def _wxyz(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """A rotation matrix (3, 3) as a unit quaternion (w, x, y, z)."""
    m = np.asarray(rotation, dtype=float)
    w = np.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    x = np.copysign(np.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2, m[2, 1] - m[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2, m[0, 2] - m[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2, m[1, 0] - m[0, 1])
    return (float(w), float(x), float(y), float(z))


class RobotDrawing:
    """The robot's capsules in the page under ``name``, moved by :meth:`pose`."""

    def __init__(self, scene, shapes: RobotShapes, name: str, rgb, opacity: float | None = None) -> None:
        from kgp.viewer.scene import z_to

        self.shapes = shapes
        self.handles = [scene.add_mesh_simple(f"{name}/capsule{c}", *capsule_mesh(r, length), color=rgb, opacity=opacity)
                        for c, (r, length) in enumerate(zip(shapes.radii, shapes.lengths))]
        for k, (centre, axis, radius, length) in enumerate(shapes.cylinders):
            scene.add_mesh_simple(f"{name}/base{k}", *_cylinder(radius, length), color=BASE_RGB, opacity=opacity,
                                  wxyz=z_to(axis), position=tuple(centre))

    def pose(self, q) -> None:
        centres, orientations = self.shapes.poses(q)
        for handle, centre, wxyz in zip(self.handles, centres, orientations):
            handle.position, handle.wxyz = centre, wxyz


def serve(workspace: Workspace, motion: ViewMotion | None, port: int, seconds: float | None, announce) -> None:
    """Serve the page on 127.0.0.1:``port`` until Ctrl-C (KeyboardInterrupt, raised on) or ``seconds`` have passed;
    ``announce(url)`` is called once it listens. The server is stopped on every way out."""
    check_port(port)
    viser = import_viser()
    shapes = RobotShapes(workspace)
    with contextlib.redirect_stdout(io.StringIO()):  # its banner: the URL is announced below, once
        server = viser.ViserServer(host=HOST, port=port, verbose=False)
    try:
        if server.get_port() != port:  # taken between the check and the start
            raise ViewerError(f"port {port} on {HOST} is in use; give another with --port")
        player = _populate(server, workspace, shapes, motion)
        announce(f"http://{HOST}:{port}/")
        deadline = None if seconds is None else time.monotonic() + seconds
        while deadline is None or time.monotonic() < deadline:
            time.sleep(1.0 / FPS)
            player.tick(1.0 / FPS)
    finally:
        server.stop()


def _populate(server, workspace: Workspace, shapes: RobotShapes, motion: ViewMotion | None) -> Player:
    """Draw the scene and the motion's ghosts and trace; the GUI; the camera looking at the robot."""
    from kgp.pictures.camera import frame_camera, robot_points

    scene = server.scene
    scene.set_up_direction("+z")
    server.gui.configure_theme(show_share_button=False, control_layout="fixed")  # no share link: nothing leaves 127.0.0.1
    _add_obstacles(scene, workspace)
    robot = RobotDrawing(scene, shapes, "/robot", ROBOT_RGB)
    states = np.zeros((1, shapes.model.dof)) if motion is None else motion.states
    camera = frame_camera(workspace, robot_points(workspace, states[:: max(1, len(states) // 12)]), "auto")
    server.initial_camera.position, server.initial_camera.look_at = camera.eye, camera.target
    server.initial_camera.up = (0.0, 0.0, 1.0)
    server.initial_camera.fov = np.radians(camera.fov)
    server.gui.add_markdown(f"**{workspace.name}**" + ("" if motion is None else f" · {motion.source}"))
    if motion is None:
        robot.pose(states[0])
        server.gui.add_markdown(f"zero configuration: clearance {shapes.nearest(states[0]).text()}")
        return Player(robot, None, None, None, None)
    for name, q, rgb in (("/start", motion.states[0], START_RGB), ("/goal", motion.states[-1], GOAL_RGB)):
        RobotDrawing(scene, shapes, name, rgb, GHOST_OPACITY).pose(q)
    from kgp.robot import get_robot

    arm = get_robot(workspace.robot)
    flange = arm.tool_positions(motion.states, workspace.base)
    if len(flange) > 1:
        segments = np.stack([flange[:-1], flange[1:]], axis=1)
        scene.add_line_segments("/trace", segments, colors=TRACE_RGB, thickness=3.0, thickness_units="screen")
    nearest = clearances(shapes, motion.waypoints)
    marks = arm.tool_positions(motion.waypoints, workspace.base)
    scene.add_point_cloud("/waypoints", np.atleast_2d(marks), np.array([_band(n.distance) for n in nearest], dtype=np.uint8),
                          point_size=0.025, point_shape="circle")
    return Player(robot, motion, nearest, *_controls(server, motion, nearest))


def _controls(server, motion: ViewMotion, nearest) -> tuple:
    gui = server.gui
    duration = float(motion.times[-1])
    slider = gui.add_slider("time [s]", min=0.0, max=max(duration, 1e-3), step=max(duration, 1e-3) / 1000, initial_value=0.0)
    playing = gui.add_checkbox("play", True)
    readout = gui.add_markdown("")
    rows = "\n".join(f"| {i} | {t:.2f} | {n.text()} |" for i, (t, n) in enumerate(zip(motion.waypoint_times, nearest)))
    with gui.add_folder("clearance at each waypoint", expand_by_default=False):
        gui.add_markdown("| # | t [s] | clearance |\n|---|---|---|\n" + rows)
    return slider, playing, readout


class Player:
    """Moves the robot to the slider's time; :meth:`tick` advances it while ``play`` is ticked (looping)."""

    def __init__(self, robot: RobotDrawing, motion, nearest, slider, playing, readout=None) -> None:
        self.robot, self.motion, self.nearest = robot, motion, nearest
        self.slider, self.playing, self.readout = slider, playing, readout
        if slider is not None:
            slider.on_update(lambda _event: self.show(float(slider.value)))
            self.show(0.0)

    def show(self, t: float) -> None:
        q = self.motion.at(t)
        self.robot.pose(q)
        k = int(np.searchsorted(self.motion.waypoint_times, t + 1e-9, side="right")) - 1
        k = min(max(k, 0), len(self.nearest) - 1)
        self.readout.content = (f"t = {t:.2f} s of {self.motion.times[-1]:.2f} s · after waypoint {k} of "
                                f"{len(self.nearest) - 1}\n\nclearance here: {self.robot.shapes.nearest(q).text()}")

    def tick(self, dt: float) -> None:
        if self.slider is None or not self.playing.value:
            return
        duration = float(self.motion.times[-1])
        self.slider.value = 0.0 if duration <= 0 else (float(self.slider.value) + dt) % duration
