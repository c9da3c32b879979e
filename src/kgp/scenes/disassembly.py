"""The paper's disassembly cell and random box scenes (templates ``disassembly``, ``round``, ``random``).

Every template is a pure function of its seed, so a scene can be regenerated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kgp.errors import InputError
from kgp.scenes.common import SCENE_ROBOT
from kgp.world.workspace import Box, Cylinder, Workspace

#: The table the robot is bolted to, 0.15 m from its back edge: its top is the
#: plane z = 0 [m]; behind the table the arm may reach down.
TABLE = Box("table", center=(0.55, 0.0, -0.03), size=(1.4, 1.6, 0.06))


@dataclass(frozen=True)
class _Item:
    name: str
    size: tuple[float, float, float]  # full extents [m]; x points towards the robot
    radius: tuple[float, float]  # allowed distance of its centre from the base [m]


#: The objects of the paper's disassembly cell (sizes of real ones, boxed).
DISASSEMBLY_ITEMS: tuple[_Item, ...] = (
    _Item("desktop", (0.42, 0.2, 0.42), (0.45, 0.65)),  # tower PC being taken apart
    _Item("monitor", (0.10, 0.55, 0.48), (0.50, 0.70)),  # screen on its stand
    _Item("screwdriver_box", (0.12, 0.26, 0.07), (0.35, 0.60)),
    _Item("container", (0.30, 0.40, 0.18), (0.40, 0.60)),  # disassembly bin
)


def _footprint_radius(size) -> float:
    return 0.5 * math.hypot(size[0], size[1])


def _on_table(x: float, y: float, foot: float) -> bool:
    return abs(x - TABLE.center[0]) + foot < TABLE.size[0] / 2 and abs(y - TABLE.center[1]) + foot < TABLE.size[1] / 2


def disassembly(seed: int, name: str | None = None) -> Workspace:
    """The paper's disassembly cell with seeded placements.

    A desktop computer, a monitor, a screwdriver box and a disassembly
    container stand on the table around the robot, each facing it, at reach
    distances of real cells, without overlapping each other or the base.
    """
    rng = np.random.default_rng(seed)
    for _attempt in range(1000):
        placed: list[tuple[float, float, float]] = []  # x, y, footprint radius
        boxes = [TABLE]
        ok = True
        for item in DISASSEMBLY_ITEMS:
            for _try in range(200):
                r = rng.uniform(*item.radius)
                theta = rng.uniform(-math.pi, math.pi)
                x, y = r * math.cos(theta), r * math.sin(theta)
                foot = _footprint_radius(item.size)
                if r - foot < 0.18:  # keep clear of the base housing and shoulder
                    continue
                if any(math.hypot(x - px, y - py) < foot + pr + 0.04 for px, py, pr in placed):
                    continue
                if not _on_table(x, y, foot):
                    continue
                yaw = theta + rng.uniform(-0.3, 0.3)
                yaw = math.atan2(math.sin(yaw), math.cos(yaw))
                placed.append((x, y, foot))
                boxes.append(
                    Box(item.name, center=(round(x, 4), round(y, 4), item.size[2] / 2), size=item.size, rpy=(0.0, 0.0, round(yaw, 4)))
                )
                break
            else:
                ok = False
                break
        if ok:
            return Workspace(name=name or f"disassembly-{seed}", obstacles=tuple(boxes), robot=SCENE_ROBOT)
    raise RuntimeError("could not place the disassembly objects")  # pragma: no cover


def random_boxes(seed: int, count: int = 4, name: str | None = None) -> Workspace:
    """The table and ``count`` random upright boxes on it, within the arm's reach."""
    if count < 0:
        raise InputError(f"count must be >= 0, got {count}")
    rng = np.random.default_rng(seed)
    boxes = [TABLE]
    for i in range(count):
        while True:
            size = tuple(float(v) for v in np.round(rng.uniform([0.05, 0.05, 0.05], [0.35, 0.35, 0.45]), 3))
            r = rng.uniform(0.3, 0.8)
            theta = rng.uniform(-math.pi, math.pi)
            foot = _footprint_radius(size)
            if r - foot >= 0.18 and _on_table(r * math.cos(theta), r * math.sin(theta), foot):
                break
        boxes.append(
            Box(
                f"box{i + 1}",
                center=(round(r * math.cos(theta), 4), round(r * math.sin(theta), 4), size[2] / 2),
                size=size,
                rpy=(0.0, 0.0, round(float(rng.uniform(-math.pi, math.pi)), 4)),
            )
        )
    return Workspace(name=name or f"random-{seed}", obstacles=tuple(boxes), robot=SCENE_ROBOT)


def rounded(workspace: Workspace) -> Workspace:
    """The disassembly cell's round objects as cylinders (format kgp-workspace/3): the ``container`` an upright
    bin 0.02 m wider than the box is deep, as tall; the ``screwdriver_box`` a cylinder lying along its long side.
    Other obstacles are kept; the cylinders stand where the boxes stood, inside the same footprint radius."""
    out = []
    for box in workspace.obstacles:
        if box.name == "container":
            out.append(Cylinder(box.name, box.center, round(box.size[0] / 2 + 0.02, 4), box.size[2]))
        elif box.name == "screwdriver_box":  # roll -pi/2 turns the cylinder's z onto the box's y, then the box's yaw
            out.append(Cylinder(box.name, box.center, round(box.size[2] / 2, 4), box.size[1], (round(-math.pi / 2, 4), 0.0, box.rpy[2])))
        else:
            out.append(box)
    return Workspace(name=workspace.name, obstacles=tuple(out), robot=workspace.robot, base=workspace.base, human=workspace.human,
                     tasks=workspace.tasks)


def disassembly_round(seed: int, name: str | None = None) -> Workspace:
    """:func:`disassembly` with its bin and screwdriver box as cylinders (:func:`rounded`)."""
    return rounded(disassembly(seed, name=name or f"round-{seed}"))
