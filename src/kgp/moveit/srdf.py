"""An SRDF's ``disable_collisions``: the link pairs MoveIt does not check, as a workspace's ``allowed_collisions``.

Only ``<disable_collisions link1="..." link2="..."/>`` is read (groups, end effectors and virtual
joints are MoveIt's planning setup, not geometry). Pairs naming a link the robot's URDF does not
have (a gripper's links, when kgp models the gripper as a tool) are left out and counted.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET

from kgp.errors import FormatError, shown
from kgp.files.reading import MAX_URDF_BYTES, read_bounded_text


def read_srdf(path: str | os.PathLike) -> list[tuple[str, str]]:
    """Every ``disable_collisions`` pair of the SRDF at ``path``, in file order; FormatError (one line) otherwise."""
    text = read_bounded_text(path, MAX_URDF_BYTES, "SRDF", FormatError)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise FormatError(f"{path}: not valid XML: {exc}") from None
    if root.tag != "robot":
        raise FormatError(f"{path}: not an SRDF (its root element is <{root.tag}>, not <robot>)")
    pairs = []
    for number, element in enumerate(root.iter("disable_collisions")):
        a, b = element.get("link1"), element.get("link2")
        if not a or not b:
            raise FormatError(f"{path}: disable_collisions {number} needs link1 and link2, got {shown(a)} and {shown(b)}")
        if a != b:
            pairs.append((a, b))
    return pairs


def robot_pairs(pairs: list[tuple[str, str]], links) -> tuple[list[tuple[str, str]], int]:
    """(the pairs whose two links are both in ``links``, how many were left out)."""
    known = set(links)
    kept = [pair for pair in pairs if pair[0] in known and pair[1] in known]
    return kept, len(pairs) - len(kept)
