"""Where a picture's camera stands: fitted to the robot's reach and the scene, from a side that sees the robot.

Pure numpy (no renderer): :mod:`kgp.pictures.render` draws what :func:`frame_camera` chooses, and tests check the
choice itself. The words: *points of interest* are the points the picture must show unhidden (the robot's
link origins at each configuration drawn, the flange trace) [m] (N, 3); the *facing* is the horizontal
direction from the robot's base to its work (task regions, else the obstacles within reach).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from kgp.errors import InputError
from kgp.robot import get_robot
from kgp.world.workspace import Workspace

#: The views a picture can be asked for; ``auto`` picks the side that hides the least of the robot.
VIEWS = ("auto", "front", "side", "top", "iso")
#: Vertical field of view [deg].
FOV_DEG = 40.0
#: Room left around the framed region, as a fraction of the distance needed to fit it.
PADDING = 0.06
#: Obstacles farther than this from the reach sphere are cut to it for framing [m] (a floor, a tall shelf's top).
REACH_MARGIN = 0.12
#: Room around the points of interest [m]: the links' shapes reach past their origins.
LINK_RADIUS = 0.08
#: (azimuth from the facing [deg], elevation [deg]) of each named view: ``front`` looks at the work from behind
#: the robot, ``side`` from its left, ``iso`` from behind-left and above, ``top`` straight down.
NAMED = {"front": (180.0, 18.0), "side": (90.0, 18.0), "iso": (135.0, 35.0), "top": (180.0, 89.0)}
#: Candidate directions ``auto`` scores: azimuths every 30 deg at three elevations.
CANDIDATES = tuple((float(a), float(e)) for e in (35.0, 20.0, 55.0) for a in range(0, 360, 30))


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: ``eye`` and ``target`` [m] (3,), ``up`` (3,) unit, vertical ``fov`` [deg], clip planes [m]."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float]
    fov: float = FOV_DEG
    near: float = 0.05
    far: float = 20.0


def parse_size(text: str, what: str = "--size") -> tuple[int, int]:
    """``WxH`` [px] as (width, height), each 16-4096; InputError otherwise."""
    parts = str(text).lower().split("x")
    try:
        width, height = (int(p) for p in parts)
    except ValueError:
        raise InputError(f"{what} must be WIDTHxHEIGHT in pixels (e.g. 640x480), got {text!r}") from None
    if not (16 <= width <= 4096 and 16 <= height <= 4096):
        raise InputError(f"{what}: width and height must be 16-4096 px, got {text!r}")
    return width, height


def check_view(view: str, what: str = "--view") -> str:
    if view not in VIEWS:
        raise InputError(f"{what} must be one of {', '.join(VIEWS)}, got {view!r}")
    return view


@lru_cache(maxsize=8)
def reach(robot_name: str) -> float:
    """How far [m] the robot's link origins get from its base (256 seeded configurations, the flange included)."""
    robot = get_robot(robot_name)
    frames = robot.link_frames(robot.sample(np.random.default_rng(0), 256))
    return float(np.linalg.norm(frames[:, :, :3, 3], axis=-1).max())


def robot_points(workspace: Workspace, configurations) -> np.ndarray:
    """The robot's link origins and their midpoints at each configuration (C, 6) [rad], as points (N, 3) [m]."""
    qs = np.atleast_2d(np.asarray(configurations, dtype=float))
    origins = get_robot(workspace.robot).link_frames(qs, workspace.base)[:, :, :3, 3]
    middles = (origins[:, 1:] + origins[:, :-1]) / 2
    return np.concatenate([origins, middles], axis=1).reshape(-1, 3)


def _boxes(workspace: Workspace) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    return [(np.asarray(o.center, dtype=float), o.rotation, np.asarray(o.half_extents, dtype=float)) for o in workspace.obstacles]


def _clipped_bounds(workspace: Workspace, supports: bool = True) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each obstacle's world bounding box cut to the robot's reach box [m]; a box wholly outside it is left out, and
    without ``supports`` so are the robot's supports (a floor, table or pedestal under the base, its top at the base)
    and what stands under them (a table's legs)."""
    base = np.asarray(workspace.base, dtype=float)
    radius = reach(workspace.robot) + REACH_MARGIN
    lo_reach, hi_reach = base - radius, base + radius
    boxes = []
    for obstacle in workspace.obstacles:
        corners = obstacle.corners() if obstacle.shape == "box" else _obb_corners(obstacle)
        boxes.append((np.maximum(corners.min(axis=0), lo_reach), np.minimum(corners.max(axis=0), hi_reach)))
    holding = [hi[2] <= base[2] + 0.02 and np.all(lo[:2] <= base[:2]) and np.all(base[:2] <= hi[:2]) for lo, hi in boxes]
    if not supports:
        held = [box for box, support in zip(boxes, holding) if support]
        boxes = [(lo, hi) for (lo, hi), support in zip(boxes, holding) if not support and not any(
            hi[2] <= s_lo[2] + 0.02 and np.all(lo[:2] >= s_lo[:2] - 0.02) and np.all(hi[:2] <= s_hi[:2] + 0.02) for s_lo, s_hi in held)]
    return [(lo, hi) for lo, hi in boxes if np.all(lo <= hi)]


def _obb_corners(obstacle) -> np.ndarray:
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    return np.asarray(obstacle.center) + (signs * obstacle.half_extents) @ obstacle.rotation.T


def facing(workspace: Workspace) -> float:
    """The azimuth [rad] from the base to the work: the task regions' centres, else the centres of the obstacles within
    reach that are not the robot's support (a table or pedestal under the base); 0 (+x) with neither."""
    base = np.asarray(workspace.base, dtype=float)
    if workspace.tasks:
        centres = np.array([task.center for task in workspace.tasks], dtype=float)
    else:
        centres = np.array([(lo + hi) / 2 for lo, hi in _clipped_bounds(workspace, supports=False)])
    if not len(centres):
        return 0.0
    direction = (centres[:, :2] - base[:2]).mean(axis=0)
    return float(math.atan2(direction[1], direction[0])) if np.linalg.norm(direction) > 1e-6 else 0.0


def direction(azimuth: float, elevation: float) -> np.ndarray:
    """The unit vector from the target to the eye for an azimuth and elevation [rad]."""
    return np.array([math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth), math.sin(elevation)])


def crossings(workspace: Workspace, eye: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Whether each obstacle crosses each line of sight from ``eye`` to ``points`` (N, 3) [m], (K, N) bool.

    A line crosses an obstacle's oriented bounding box (its box; a cylinder's or sphere's fitted box) short of its
    point: the last 2 cm are not counted, so an obstacle the robot touches does not hide the touching point."""
    eye = np.asarray(eye, dtype=float)
    points = np.atleast_2d(np.asarray(points, dtype=float))
    out = np.zeros((len(workspace.obstacles), len(points)), dtype=bool)
    lengths = np.linalg.norm(points - eye, axis=1)
    ends = np.clip(1.0 - 0.02 / np.maximum(lengths, 1e-9), 0.0, 1.0)
    for k, (centre, rotation, half) in enumerate(_boxes(workspace)):
        origin = (eye - centre) @ rotation  # the box's frame
        delta = (points - centre) @ rotation - origin
        inside = np.abs(origin) <= half
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (-half - origin) / delta, (half - origin) / delta
        flat = delta == 0  # parallel to a slab: inside it all along, or never
        near = np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(t0, t1)).max(axis=1)
        far = np.where(flat, np.where(inside, np.inf, -np.inf), np.maximum(t0, t1)).min(axis=1)
        out[k] = (near <= far) & (far >= 0.0) & (near <= ends)
    return out


def _fit(lo: np.ndarray, hi: np.ndarray, toward_eye: np.ndarray, up_hint: np.ndarray, aspect: float) -> Camera:
    """The camera on ``toward_eye`` from the centre of the box ``lo``-``hi`` [m] that sees all of it."""
    target = (lo + hi) / 2
    back = toward_eye / np.linalg.norm(toward_eye)
    right = np.cross(up_hint, back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]) - target
    tan_v = math.tan(math.radians(FOV_DEG) / 2)
    tan_h = tan_v * aspect
    along = corners @ back
    needed = np.maximum(along + np.abs(corners @ right) / tan_h, along + np.abs(corners @ up) / tan_v)
    distance = max(float(needed.max()) * (1 + PADDING), 0.3)
    eye = target + back * distance
    radius = float(np.linalg.norm(hi - lo)) / 2
    return Camera(tuple(eye), tuple(target), tuple(up), FOV_DEG, max(0.02, distance - radius * 1.5 - 0.1), distance + radius * 2 + 1.0)


def frame_camera(workspace: Workspace, points, view: str = "auto", aspect: float = 4 / 3) -> Camera:
    """The camera of a ``view`` (:data:`VIEWS`) that frames the robot's reach around ``points`` [m] (N, 3) (the points of
    interest, all of them) and the obstacles within reach; ``aspect`` is width / height."""
    check_view(view)
    points = np.atleast_2d(np.asarray(points, dtype=float))
    base = np.asarray(workspace.base, dtype=float)
    bounds = _clipped_bounds(workspace, supports=False) + [(points.min(axis=0) - LINK_RADIUS, points.max(axis=0) + LINK_RADIUS)]
    lo = np.min([b[0] for b in bounds], axis=0)
    hi = np.max([b[1] for b in bounds], axis=0)
    lo[2] = min(lo[2], base[2])  # the robot's foot stays in the picture
    work = facing(workspace)
    choices = [NAMED[view]] if view != "auto" else CANDIDATES
    best, best_score = None, math.inf
    for azimuth, elevation in choices:
        toward = direction(work + math.radians(azimuth), math.radians(elevation))
        up_hint = np.array([0.0, 0.0, 1.0]) if elevation < 80 else -direction(work + math.radians(azimuth), 0.0)
        camera = _fit(lo, hi, toward, up_hint, aspect)
        crossed = crossings(workspace, np.asarray(camera.eye), points) if view == "auto" else np.zeros((0, 1), bool)
        blocked = float(crossed.any(axis=0).mean()) if len(crossed) else 0.0
        hidden = float(crossed.any(axis=1).sum())
        # most of all see the robot; then prefer a view from behind and above it, then few obstacles in the way
        score = 10.0 * blocked + abs(((azimuth - 135.0 + 180.0) % 360.0) - 180.0) / 180.0 + abs(elevation - 35.0) / 90.0 + 0.2 * hidden
        if score < best_score:
            best, best_score = camera, score
    return best
