"""A robot's kinematic tree and collision shapes, read from its URDF.

Only what collision checking needs: joint origins and axes, and per link the
``<collision>`` elements. Capsules follow pybullet's URDF extension
``<capsule radius length>`` (axis along the shape's local z, ``length`` the
distance between the two sphere centres); ``<sphere>`` is a capsule of length
0; ``<cylinder>`` is allowed on the root link only (the base housing, which
never moves). Any other shape is refused, never dropped: a checker that
silently ignored a shape would pass configurations that collide.

``parse_urdf(..., strict=False)`` is the robot model's reading (:mod:`kgp.robot`):
it also accepts ``<box>`` anywhere and ``<cylinder>`` on moving links (which
pybullet checks but the exact checker does not), recording them in
:attr:`RobotModel.others`; meshes and unknown shapes are refused either way.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections import Counter
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from kgp.errors import FormatError, shown
from kgp.files.reading import MAX_URDF_BYTES, read_bounded_text
from kgp.world.rotations import rpy_matrix

#: Joint types that move; ``fixed`` joints are kept as rigid links (pybullet does the same).
MOVING_JOINTS = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True, eq=False)
class Joint:
    """One URDF joint: ``child`` frame = ``parent`` frame @ origin @ motion(q) about/along ``axis``.

    Attributes:
        name: the URDF joint name.
        kind: ``revolute``, ``continuous``, ``prismatic`` or ``fixed``.
        parent, child: link indices into :attr:`RobotModel.links`.
        rotation: origin rotation (3, 3); translation: origin offset [m] (3,).
        axis: unit axis in the joint frame (3,).
        lower, upper: the ``<limit>`` [rad] or [m] (NaN where the URDF gives none).
        velocity: the ``<limit velocity>`` [rad/s] or [m/s] (NaN where the URDF gives none).
    """

    name: str
    kind: str
    parent: int
    child: int
    rotation: np.ndarray
    translation: np.ndarray
    axis: np.ndarray
    lower: float = math.nan
    upper: float = math.nan
    velocity: float = math.nan


@dataclass(frozen=True, eq=False)
class CapsuleShape:
    """A capsule on link ``link``: every point within ``radius`` [m] of the segment ``p0``-``p1`` (link frame [m])."""

    link: int
    p0: np.ndarray
    p1: np.ndarray
    radius: float


@dataclass(frozen=True, eq=False)
class CylinderShape:
    """A solid cylinder on link ``link``: centre [m] (3,) and unit axis (3,) in the link frame, half length and radius [m]."""

    link: int
    center: np.ndarray
    axis: np.ndarray
    half_length: float
    radius: float


@dataclass(frozen=True, eq=False)
class RobotModel:
    """A robot as collision checking sees it.

    Attributes:
        name: the URDF robot name.
        links: link names; index 0 is the root (the fixed base).
        joints: in an order where every parent link comes before its child.
        capsules: the capsules of every link, in URDF order.
        cylinders: cylinders of the root link (static shapes).
        others: ``(link name, shape tag)`` of the primitives the exact checker cannot test
            (only with ``strict=False``: boxes, cylinders on moving links).
    """

    name: str
    links: tuple[str, ...]
    joints: tuple[Joint, ...]
    capsules: tuple[CapsuleShape, ...]
    cylinders: tuple[CylinderShape, ...]
    others: tuple[tuple[str, str], ...] = ()

    @property
    def dof(self) -> int:
        return sum(j.kind in MOVING_JOINTS for j in self.joints)

    def parent_of(self, link: int) -> int:
        """The parent link's index (-1 for the root)."""
        for joint in self.joints:
            if joint.child == link:
                return joint.parent
        return -1

    def self_pairs(self) -> list[tuple[int, int]]:
        """Link pairs whose shapes are tested against each other: every pair but parent/child.

        pybullet's rule with ``URDF_USE_SELF_COLLISION_EXCLUDE_PARENT``; the root
        link (static) is tested against every link that is not its child.
        """
        shaped = sorted({c.link for c in self.capsules} | {c.link for c in self.cylinders})
        return [
            (a, b)
            for i, a in enumerate(shaped)
            for b in shaped[i + 1 :]
            if self.parent_of(b) != a and self.parent_of(a) != b
        ]


def _floats(text: str | None, count: int, what: str, default: str) -> np.ndarray:
    parts = (text if text is not None else default).split()
    wanted = "a finite number" if count == 1 else f"{count} finite numbers"
    try:
        values = np.array([float(p) for p in parts])
    except ValueError:
        raise FormatError(f"{what} must be {wanted}, got {shown(text)}") from None
    if values.shape != (count,) or not np.all(np.isfinite(values)):
        raise FormatError(f"{what} must be {wanted}, got {shown(text)}")
    return values


def _origin(element, what: str) -> tuple[np.ndarray, np.ndarray]:
    origin = element.find("origin")
    xyz = _floats(None if origin is None else origin.get("xyz"), 3, f"{what} origin xyz", "0 0 0")
    rpy = _floats(None if origin is None else origin.get("rpy"), 3, f"{what} origin rpy", "0 0 0")
    return rpy_matrix(rpy), xyz


def _positive(element, name: str, what: str, allow_zero: bool = False) -> float:
    value = _floats(element.get(name), 1, f"{what} {name}", "")[0] if element.get(name) is not None else math.nan
    if not (value > 0 or (allow_zero and value == 0)):
        raise FormatError(f"{what} needs a positive {name} [m], got {element.get(name)!r}")
    return float(value)


def _limits(element, name: str, source: str) -> tuple[float, float, float]:
    """(lower, upper, velocity) of a joint's ``<limit>``, NaN for each it does not give."""
    limit = element.find("limit")
    if limit is None:
        return math.nan, math.nan, math.nan
    values = []
    for key in ("lower", "upper", "velocity"):
        text = limit.get(key)
        values.append(math.nan if text is None else float(_floats(text, 1, f"{source}: joint {name!r} limit {key}", "")[0]))
    return values[0], values[1], values[2]


def _link_names(root, source: str) -> list[str]:
    """The ``<link>`` names, in file order; refused unless every link has one and no link or joint name repeats
    (a repeated name would merge two links, or spread one joint's value over several)."""
    links = [link.get("name") for link in root.findall("link")]
    if not links or any(not name for name in links):
        raise FormatError(f"{source}: every <link> needs a name")
    for kind, names in (("link", links), ("joint", [j.get("name", "?") for j in root.findall("joint")])):
        twice = next((name for name, count in Counter(names).items() if count > 1), None)
        if twice is not None:
            raise FormatError(f"{source}: {kind} name {shown(twice)} is given twice; every link and joint needs its own name")
    return links


def parse_urdf(text: str, source: str = "<urdf>", strict: bool = True) -> RobotModel:
    """Build a :class:`RobotModel` from URDF text; errors name ``source`` and the element.

    ``strict`` (the exact checker's reading) refuses every shape it cannot test; without it,
    boxes and moving cylinders are listed in :attr:`RobotModel.others` instead (module docstring).
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise FormatError(f"{source}: not valid XML: {exc}") from None
    links = _link_names(root, source)
    index = {name: i for i, name in enumerate(links)}
    raw_joints = []
    for element in root.findall("joint"):
        name, kind = element.get("name", "?"), element.get("type", "")
        if kind not in (*MOVING_JOINTS, "fixed"):
            raise FormatError(f"{source}: joint {name!r} has type {kind!r}; allowed: {', '.join((*MOVING_JOINTS, 'fixed'))}")
        parent, child = element.find("parent"), element.find("child")
        if parent is None or child is None or parent.get("link") not in index or child.get("link") not in index:
            raise FormatError(f"{source}: joint {name!r} needs a <parent link> and a <child link> naming links of this file")
        rotation, translation = _origin(element, f"{source}: joint {name!r}")
        axis_element = element.find("axis")
        axis = _floats(None if axis_element is None else axis_element.get("xyz"), 3, f"{source}: joint {name!r} axis", "1 0 0")
        if kind != "fixed":
            norm = float(np.linalg.norm(axis))
            if norm < 1e-12:
                raise FormatError(f"{source}: joint {name!r} has a zero axis")
            axis = axis / norm
        raw_joints.append(Joint(name, kind, index[parent.get("link")], index[child.get("link")], rotation, translation, axis,
                                *_limits(element, name, source)))
    children = [j.child for j in raw_joints]
    roots = [i for i in range(len(links)) if i not in children]
    if len(roots) != 1 or len(set(children)) != len(children):
        raise FormatError(f"{source}: the links must form one tree (one root, one parent per link)")
    # order the links root first, parents before children, so frames can be computed in one pass
    order, joints = [roots[0]], []
    while len(joints) < len(raw_joints):
        ready = [j for j in raw_joints if j.parent in order and j.child not in order]
        if not ready:
            raise FormatError(f"{source}: the joints do not connect every link to the root")
        for joint in ready:
            order.append(joint.child)
            joints.append(joint)
    remap = {old: new for new, old in enumerate(order)}
    joints = [Joint(j.name, j.kind, remap[j.parent], remap[j.child], j.rotation, j.translation, j.axis, j.lower, j.upper,
                    j.velocity) for j in joints]
    capsules, cylinders, others = [], [], []
    for element in root.findall("link"):
        link = remap[index[element.get("name")]]
        for number, collision in enumerate(element.findall("collision")):
            what = f"{source}: link {element.get('name')!r} collision {number}"
            rotation, xyz = _origin(collision, what)
            geometry = collision.find("geometry")
            shapes = list(geometry) if geometry is not None else []
            if len(shapes) != 1:
                raise FormatError(f"{what}: <geometry> must hold exactly one shape")
            shape = shapes[0]
            if shape.tag == "capsule":
                radius, half = _positive(shape, "radius", what), _positive(shape, "length", what, allow_zero=True) / 2
                offset = rotation @ np.array([0.0, 0.0, half])
                capsules.append(CapsuleShape(link, xyz - offset, xyz + offset, radius))
            elif shape.tag == "sphere":
                capsules.append(CapsuleShape(link, xyz.copy(), xyz.copy(), _positive(shape, "radius", what)))
            elif shape.tag == "cylinder" and link == 0:
                cylinders.append(CylinderShape(link, xyz, rotation[:, 2].copy(), _positive(shape, "length", what) / 2,
                                               _positive(shape, "radius", what)))
            elif not strict and shape.tag in ("cylinder", "box"):
                others.append((element.get("name"), shape.tag))
            elif not strict:
                raise FormatError(f"{what}: <{shape.tag}> is not supported; a robot's collision shapes must be "
                                  "sphere, capsule (pybullet's tag), cylinder or box (no meshes)")
            else:
                where = "the root link" if shape.tag == "cylinder" else "capsule, sphere, or cylinder on the root link"
                allowed = "capsule or sphere (cylinders only on the root link)" if shape.tag == "cylinder" else where
                raise FormatError(f"{what}: <{shape.tag}> is not supported by the exact checker; allowed: {allowed}")
    return RobotModel(root.get("name", ""), tuple(links[i] for i in order), tuple(joints), tuple(capsules), tuple(cylinders),
                      tuple(others))


@cache
def read_urdf(path: str | Path, strict: bool = True) -> RobotModel:
    """:func:`parse_urdf` of a file (cached per path: the model is read-only)."""
    path = Path(path)
    text = read_bounded_text(path, MAX_URDF_BYTES, "robot URDF", FormatError)
    return parse_urdf(text, source=str(path), strict=strict)
