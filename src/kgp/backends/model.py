"""The robot both backends check: its URDF with the workspace's tool on the last link, and the link pairs not tested.

One place decides what the arm is made of, so the pybullet reference and the fast backend
(and the packed scene of the compiled planners, :meth:`kgp.collision.CollisionChecker.kernel_scene`)
see the same shapes. The tool's capsules (:meth:`kgp.world.tool.Tool.capsules`) become ``<collision>``
elements of the tool frame's link (``tool0``) in a copy of the robot's URDF, written once per
robot and tool under the temporary folder; both backends load that copy instead of the robot's
own file. Self pairs: every pair of links with shapes except a parent and its child (pybullet's
``URDF_USE_SELF_COLLISION_EXCLUDE_PARENT``), less the workspace's ``allowed_collisions``, less
the tool against the link it is bolted to (the nearest link above tool0 that has shapes: the
tool sits on its flange face, touching it by construction). docs/robot.md lists the pairs.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from kgp.errors import FormatError, WorkspaceError
from kgp.files.atomic import atomic_write_text
from kgp.files.reading import MAX_URDF_BYTES, read_bounded_text
from kgp.geometry.urdf import read_urdf
from kgp.robot import Robot
from kgp.world.tool import Tool, capsule_origin


@dataclass(frozen=True)
class CollisionModel:
    """What the backends load for one workspace.

    Attributes:
        urdf: the URDF file to load: the robot's own, or a copy with the tool's capsules.
        allowed: link-name pairs (each sorted) whose shapes are not tested against each other.
        tool: the tool on the flange, or None.
    """

    urdf: Path
    allowed: frozenset[tuple[str, str]]
    tool: Tool | None

    def allowed_indices(self, links: tuple[str, ...]) -> frozenset[tuple[int, int]]:
        """:attr:`allowed` as sorted pairs of indices into ``links`` (a :class:`~kgp.geometry.urdf.RobotModel`'s)."""
        index = {name: i for i, name in enumerate(links)}
        return frozenset(tuple(sorted((index[a], index[b]))) for a, b in self.allowed)


def _fmt(values) -> str:
    return " ".join(f"{float(v):.12g}" for v in values)


def tool_urdf_text(text: str, link: str, tool: Tool, source: str = "<urdf>") -> str:
    """The URDF ``text`` with ``tool``'s capsules (a sphere where a capsule has no length) as collision and
    visual elements of ``link``."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise FormatError(f"{source}: not valid XML: {exc}") from None
    target = next((element for element in root.findall("link") if element.get("name") == link), None)
    if target is None:
        raise FormatError(f"{source}: no link {link!r} to carry the tool")
    for p0, p1, radius in tool.capsules():
        xyz, rpy, length = capsule_origin(p0, p1)
        for tag in ("collision", "visual"):
            element = ET.SubElement(target, tag)
            ET.SubElement(element, "origin", xyz=_fmt(xyz), rpy=_fmt(rpy))
            geometry = ET.SubElement(element, "geometry")
            if length > 0:
                ET.SubElement(geometry, "capsule", radius=f"{radius:.12g}", length=f"{length:.12g}")
            else:
                ET.SubElement(geometry, "sphere", radius=f"{radius:.12g}")
            if tag == "visual":
                material = ET.SubElement(element, "material", name="kgp_tool")
                ET.SubElement(material, "color", rgba="0.3 0.3 0.33 1")
    return ET.tostring(root, encoding="unicode")


def tool_urdf(robot: Robot, tool: Tool) -> Path:
    """The robot's URDF with ``tool`` on its last link, written once (named by its content's hash)."""
    text = read_bounded_text(robot.urdf_path, MAX_URDF_BYTES, "robot URDF", FormatError)
    merged = tool_urdf_text(text, robot.link_names[-1], tool, str(robot.urdf_path))
    digest = hashlib.sha256(merged.encode()).hexdigest()[:20]
    folder = Path(tempfile.gettempdir()) / f"kgp-urdf-{os.getuid() if hasattr(os, 'getuid') else 'user'}"
    path = folder / f"{digest}.urdf"
    if not path.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, merged)
    return path


def _bolted_to(model, link: int) -> int | None:
    """The nearest link above ``link`` that has shapes (what the tool is bolted to), or None."""
    shaped = {c.link for c in model.capsules} | {c.link for c in model.cylinders}
    parent = model.parent_of(link)
    while parent >= 0 and parent not in shaped:
        parent = model.parent_of(parent)
    return parent if parent >= 0 else None


def collision_model(workspace, robot: Robot) -> CollisionModel:
    """The :class:`CollisionModel` of ``workspace`` (its ``tool`` and ``allowed_collisions``) on ``robot``."""
    tool = workspace.tool
    urdf = robot.urdf_path if tool is None else tool_urdf(robot, tool)
    model = read_urdf(urdf, strict=False)
    links = set(model.links)
    allowed = set()
    for a, b in workspace.allowed_collisions:
        unknown = [name for name in (a, b) if name not in links]
        if unknown:
            raise WorkspaceError(f"{workspace.name}: allowed_collisions names {unknown[0]!r}, which is not a link of "
                                 f"{robot.name} (links: {', '.join(model.links)})")
        allowed.add(tuple(sorted((a, b))))
    if tool is not None:
        link = model.links.index(robot.link_names[-1])
        host = _bolted_to(model, link)
        if host is not None:
            allowed.add(tuple(sorted((model.links[link], model.links[host]))))
    return CollisionModel(Path(urdf), frozenset(allowed), tool)
