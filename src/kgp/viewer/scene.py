"""What ``kgp view`` draws: the robot's capsules along a timed motion, the flange trace, each waypoint's clearance.

Numpy and the fast checker's geometry only (no viser), so it is tested without a browser.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kgp.backends.model import collision_model
from kgp.geometry.scene import Scene
from kgp.geometry.urdf import read_urdf
from kgp.robot import Robot, get_robot
from kgp.world.workspace import Workspace

#: Densest step of an animated path [rad] (every joint): the slider's samples.
STEP_RAD = 0.02
#: Most samples kept of a trajectory CSV (500 Hz files have many): evenly picked, the ends kept.
MAX_SAMPLES = 2000
#: Samples of a trajectory CSV that stand for its waypoints (clearance listed, marked on the trace).
MAX_MARKS = 100


@dataclass(frozen=True, eq=False)
class ViewMotion:
    """A motion as the viewer plays it.

    Attributes:
        times: sample times [s] (M,), from 0, increasing.
        states: configurations [rad] (M, dof).
        waypoints: the path's waypoints [rad] (W, dof) (a trajectory's samples stand for them).
        waypoint_times: when each waypoint is reached [s] (W,).
        source: where it came from, for the page's title.
    """

    times: np.ndarray
    states: np.ndarray
    waypoints: np.ndarray
    waypoint_times: np.ndarray
    source: str

    def at(self, t: float) -> np.ndarray:
        """The configuration [rad] (dof,) at time ``t`` [s] (linear between samples, clamped to the ends)."""
        return np.array([np.interp(t, self.times, self.states[:, j]) for j in range(self.states.shape[1])])


def load_motion(path: str | os.PathLike, workspace: Workspace) -> ViewMotion:
    """A path JSON (``kgp plan --out``; timed here as ``kgp trajectory`` would, UR5e limits, stopping at each waypoint)
    or a trajectory CSV (``kgp trajectory``; its own times), checked against the workspace's robot."""
    robot = get_robot(workspace.robot)
    if Path(path).suffix.lower() == ".csv":
        from kgp.trajectory.export import read_trajectory_csv

        table = read_trajectory_csv(path)
        picks = np.unique(np.linspace(0, len(table) - 1, min(len(table), MAX_SAMPLES)).round().astype(int))
        times, states = table[picks, 0] - table[0, 0], table[picks, 1:7]
        from kgp.planner.pathfile import robot_waypoints

        robot_waypoints(states, robot, path)
        marks = np.unique(np.linspace(0, len(states) - 1, min(len(states), MAX_MARKS)).round().astype(int))
        return ViewMotion(times, states, states[marks], times[marks], str(path))
    from kgp.errors import FormatError
    from kgp.planner.pathfile import read_path, robot_waypoints

    waypoints = robot_waypoints(read_path(path)["waypoints"], robot, path)
    if not len(waypoints):
        raise FormatError(f"{path}: the path has no waypoints (a failed plan); nothing to play")
    return timed_path(waypoints, robot, str(path))


def timed_path(waypoints: np.ndarray, robot: Robot, source: str = "") -> ViewMotion:
    """``waypoints`` (W, dof) [rad] sampled every :data:`STEP_RAD` and timed at ``robot``'s limits, stopping at each."""
    from kgp.robot.metrics import densify
    from kgp.trajectory.limits import Limits, arrival_times

    waypoints = np.atleast_2d(np.asarray(waypoints, dtype=float))
    states = densify(waypoints, STEP_RAD)
    arc = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(states, axis=0)).max(axis=1))])
    corners = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(waypoints, axis=0)).max(axis=1))])
    limits = Limits.of(robot)
    times = arrival_times(waypoints, arc, limits)
    times = np.maximum.accumulate(times) + np.arange(len(times)) * 1e-9  # strictly increasing for interpolation
    return ViewMotion(times, states, waypoints, arrival_times(waypoints, corners, limits), source)


@dataclass(frozen=True)
class Nearest:
    """The closest tested pair at one configuration: its signed distance [m] and names (link, obstacle or link)."""

    distance: float
    link: str
    other: str

    def text(self) -> str:
        if not math.isfinite(self.distance):
            return "nothing to test"
        return f"{self.distance * 1000:.1f} mm ({self.link} - {self.other})"


class RobotShapes:
    """The robot's collision shapes (the fast checker's capsules and base cylinders) in ``workspace``.

    Attributes:
        radii, lengths: each capsule's radius and axis length [m] (C,).
        cylinders: the root link's static cylinders as (centre (3,), axis (3,), radius, length) [m], world frame.
    """

    def __init__(self, workspace: Workspace) -> None:
        collision = collision_model(workspace, get_robot(workspace.robot))  # the checkers' robot: its tool, its pairs
        self.model = read_urdf(collision.urdf)
        self._scene = Scene(self.model, workspace.base, workspace.obstacles, allowed=collision.allowed_indices(self.model.links))
        self.radii = np.array([c.radius for c in self.model.capsules])
        self.lengths = np.array([float(np.linalg.norm(np.asarray(c.p1) - c.p0)) for c in self.model.capsules])
        moving = [j for j in self.model.joints if j.kind != "fixed"]
        self._turning = self.model.links[moving[0].child] if moving else ""
        base = np.asarray(workspace.base, dtype=float)
        self.cylinders = [(base + y.center, np.asarray(y.axis, dtype=float), y.radius, 2 * y.half_length) for y in self.model.cylinders]

    def poses(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Each capsule's centre [m] (C, 3) and orientation (C, 4) (w, x, y, z: its local z along its axis) at ``q`` [rad]."""
        ends = self._scene.segments(np.asarray(q, dtype=float))
        return (ends[:, 0] + ends[:, 1]) / 2, np.array([z_to(b - a) for a, b in ends])

    def nearest(self, q) -> Nearest:
        """The closest pair at ``q`` [rad]: a contact of any kind first; else an obstacle's (or the worker's arm's) to a
        link past the first (which only turns in place), where the scene has any; else the robot's own links and base
        (its wrists are always close to each other: not what a clearance asks about)."""
        found = self._scene.contacts(np.asarray(q, dtype=float), within=np.inf)
        # the first moving link only turns in place above the base: its gap to the table it stands on never changes
        outside = [c for c in found if c.kind not in ("self", "base") and c.link != self._turning]
        touching = [c for c in found if c.distance <= 0]  # a contact of any kind comes first
        chosen = (touching or outside or found)[:1]
        if not chosen:
            return Nearest(math.inf, "", "")
        return Nearest(chosen[0].distance, chosen[0].link, chosen[0].other)


def z_to(vector) -> np.ndarray:
    """The unit quaternion (w, x, y, z) turning +z onto ``vector`` (3,) (identity for a zero vector)."""
    v = np.asarray(vector, dtype=float)
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    v = v / n
    if v[2] < -1 + 1e-12:
        return np.array([0.0, 1.0, 0.0, 0.0])
    q = np.array([1.0 + v[2], -v[1], v[0], 0.0])  # half-way quaternion between z and v
    return q / np.linalg.norm(q)


def capsule_mesh(radius: float, length: float, sides: int = 16, rings: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Vertices [m] (V, 3) and triangles (F, 3) of a capsule along z, centred at the origin: a tube of ``length``
    between two hemispheres of ``radius``."""
    rows = []  # (z, ring radius) from the bottom pole to the top
    for i in range(rings + 1):
        a = -math.pi / 2 + (math.pi / 2) * i / rings
        rows.append((-length / 2 + radius * math.sin(a), radius * math.cos(a)))
    for i in range(rings + 1):
        a = (math.pi / 2) * i / rings
        rows.append((length / 2 + radius * math.sin(a), radius * math.cos(a)))
    turn = np.linspace(0, 2 * math.pi, sides, endpoint=False)
    vertices = np.array([[r * math.cos(t), r * math.sin(t), z] for z, r in rows for t in turn])
    faces = []
    for i in range(len(rows) - 1):
        for j in range(sides):
            a, b = i * sides + j, i * sides + (j + 1) % sides
            c, d = a + sides, b + sides
            faces += [(a, b, d), (a, d, c)]
    return vertices, np.array(faces, dtype=np.int32)


def clearances(shapes: RobotShapes, states: np.ndarray) -> list[Nearest]:
    """The closest pair at each configuration of ``states`` (N, dof) [rad]."""
    return [shapes.nearest(q) for q in np.atleast_2d(states)]
