"""Templates ``table`` (goals on a table among objects) and ``table-under`` (goals under its top)."""

from __future__ import annotations

import math

import numpy as np

from kgp.scenes.common import SCENE_ROBOT, Frame, Mount, resolved_mount, with_reachable_tasks, within
from kgp.world.obstacles import Cylinder, Obstacle
from kgp.world.workspace import Workspace

#: Ranges of a real cell [m] (docs/workspaces.md, "Scene families").
TOP = (-0.4, 0.4)  # the top's height relative to the base's top face
SIZE = (0.5, 1.5)
NEAR = (0.3, 0.5)  # the near edge's distance from the base axis
OBJECTS = (0, 6)
AZIMUTH = math.radians(45)
TURN = math.radians(15)


def _desk(rng: np.random.Generator, mount: Mount, top: float) -> tuple[Frame, float, float, list[Obstacle]]:
    """A table in front of the robot: its frame (origin below the near edge's middle, at the top's height), depth,
    width and boxes (top 0.03-0.05 m thick, four legs to the floor)."""
    depth, width, thick = within(*SIZE, rng), within(*SIZE, rng), within(0.03, 0.05, rng)
    frame = Frame.facing(within(*NEAR, rng), rng.uniform(-AZIMUTH, AZIMUTH), rng.uniform(-TURN, TURN), top)
    parts: list[Obstacle] = [frame.box("table_top", (depth / 2, 0.0, -thick / 2), (depth, width, thick))]
    legs = top - thick - mount.ground
    if legs > 0.02:
        parts += [frame.box(f"table_leg{k}", (x, y, -thick - legs / 2), (0.05, 0.05, legs))
                  for k, (x, y) in enumerate((x, y) for x in (0.04, depth - 0.04) for y in (-width / 2 + 0.04, width / 2 - 0.04))]
    return frame, depth, width, parts


def _objects(rng: np.random.Generator, frame: Frame, depth: float, width: float, count: int) -> list[Obstacle]:
    """``count`` boxes and upright cylinders, 0.04-0.25 m, standing on the top, not overlapping."""
    placed: list[tuple[float, float, float]] = []
    out: list[Obstacle] = []
    for i in range(count):
        for _try in range(50):
            size = rng.uniform([0.04, 0.04, 0.04], [0.25, 0.25, 0.3])
            foot = 0.5 * math.hypot(size[0], size[1])
            x, y = rng.uniform(foot, min(depth, 0.7) - foot), rng.uniform(-width / 2 + foot, width / 2 - foot)
            if x <= foot or any(math.hypot(x - px, y - py) < foot + pf + 0.05 for px, py, pf in placed):
                continue
            placed.append((x, y, foot))
            if rng.random() < 0.3:
                out.append(Cylinder(f"object{i}", frame.point((x, y, size[2] / 2)), round(float(size[0]) / 2, 4), round(float(size[2]), 4)))
            else:
                out.append(frame.box(f"object{i}", (x, y, size[2] / 2), size))
            break
    return out


def table(seed: int, name: str | None = None, mount: Mount | str | None = None) -> Workspace:
    """A table 0.5-1.5 m each way, its top 0.4 m below to 0.4 m above the base's top face, its near edge
    0.3-0.5 m from the base axis at up to +-45 deg, turned up to +-15 deg, 0-6 objects on it; the robot on a
    pedestal beside it. Task region: 0.03-0.25 m above the top, within 0.7 m of its near edge, approached
    from above (tilted up to 30 deg)."""
    rng = np.random.default_rng([seed, 0x7AB1E])
    mount = resolved_mount(mount, rng, ("pedestal",))
    for _attempt in range(100):
        top = within(*TOP, rng)
        frame, depth, width, parts = _desk(rng, mount, top)
        parts += _objects(rng, frame, depth, width, int(rng.integers(OBJECTS[0], OBJECTS[1] + 1)))
        region = frame.region("on_table", (0.05, -width / 2 + 0.05, 0.03), (min(depth, 0.7) - 0.05, width / 2 - 0.05, 0.25),
                              (0.0, 0.0, -1.0), 0.5)
        workspace = with_reachable_tasks(Workspace(name or f"table-{seed}", tuple(mount.obstacles() + parts), tasks=(region,), robot=SCENE_ROBOT), rng)
        if workspace is not None:
            return workspace
    raise RuntimeError("could not place a reachable table")  # pragma: no cover


def table_under(seed: int, name: str | None = None, mount: Mount | str | None = None) -> Workspace:
    """:func:`table`'s table with its top 0.2 m below to 0.4 m above the base's top face, 0-3 objects on it, and,
    for half the seeds, an apron (a 0.05-0.12 m board under its near edge). Task region: under the top, from
    0.06 m below it down to 0.35 m below (not below the floor), 0.05-0.4 m in from the near edge, approached
    horizontally into the table."""
    rng = np.random.default_rng([seed, 0x7AB1F])
    mount = resolved_mount(mount, rng, ("pedestal",))
    for _attempt in range(100):
        top = within(-0.2, 0.4, rng)
        frame, depth, width, parts = _desk(rng, mount, top)
        thick = parts[0].size[2]
        parts += _objects(rng, frame, depth, width, int(rng.integers(0, 4)))
        apron = within(0.05, 0.12, rng) if rng.random() < 0.5 else 0.0
        if apron:
            parts.append(frame.box("apron", (0.06, 0.0, -thick - apron / 2), (0.02, width - 0.1, apron)))
        low = max(-thick - 0.35, mount.ground - top + 0.1)
        high = -thick - max(0.06, apron + 0.02)
        region = frame.region("under_table", (0.05, -width / 2 + 0.1, low), (min(depth, 0.4), width / 2 - 0.1, max(high, low + 0.005)),
                              (1.0, 0.0, 0.0), 0.35)
        workspace = with_reachable_tasks(Workspace(name or f"table-under-{seed}", tuple(mount.obstacles() + parts), tasks=(region,), robot=SCENE_ROBOT), rng)
        if high > low and workspace is not None:
            return workspace
    raise RuntimeError("could not place a reachable table")  # pragma: no cover
