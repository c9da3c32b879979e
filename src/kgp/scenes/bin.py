"""Template ``bin``: an open box on a table, reached into from above."""

from __future__ import annotations

import math

import numpy as np

from kgp.scenes.common import KEEP_OUT, SCENE_ROBOT, Frame, Mount, resolved_mount, with_reachable_tasks, within
from kgp.world.workspace import Workspace

#: Ranges of a real cell [m] (docs/workspaces.md, "Scene families").
WALL_HEIGHT = (0.1, 0.4)
WIDTH = (0.2, 0.6)
WALL = (0.005, 0.02)
DISTANCE = (0.35, 0.7)  # the bin's centre from the base axis
AZIMUTH = math.radians(75)


def bin_scene(seed: int, name: str | None = None, mount: Mount | str | None = None) -> Workspace:
    """An open box, walls 0.1-0.4 m high and 0.005-0.02 m thick, 0.2-0.6 m wide each way, its centre
    0.35-0.7 m from the base axis at up to +-75 deg, turned freely; on the robot's table (a table mount)
    or on a table of its own in front of a pedestal (its top 0.3 m below to 0.1 m above the base).
    Task region: inside the box, 0.05 m in from the walls, approached from above."""
    rng = np.random.default_rng([seed, 0xB1])
    mount = resolved_mount(mount, rng)
    for _attempt in range(100):
        size_x, size_y, wall_h, wall = within(*WIDTH, rng), within(*WIDTH, rng), within(*WALL_HEIGHT, rng), within(*WALL, rng)
        distance, azimuth = within(*DISTANCE, rng), float(rng.uniform(-AZIMUTH, AZIMUTH))
        parts = []
        top = 0.0
        if mount.kind == "pedestal":  # a table of its own: its near edge 0.3 m or more from the base axis
            top = within(-0.3, 0.1, rng)
            near = within(0.3, 0.4, rng)
            depth, span = max(size_x, size_y) + within(0.1, 0.5, rng), max(size_x, size_y) + within(0.1, 0.6, rng)
            desk = Frame.facing(near, azimuth, 0.0, top)
            parts.append(desk.box("desk", (depth / 2, 0.0, -0.02), (depth, span, 0.04)))
            legs = top - mount.ground - 0.04
            parts += [desk.box(f"desk_leg{k}", (x, y, -0.04 - legs / 2), (0.05, 0.05, legs))
                      for k, (x, y) in enumerate((x, y) for x in (0.03, depth - 0.03) for y in (-span / 2 + 0.03, span / 2 - 0.03))]
            distance = max(distance, near + math.hypot(size_x, size_y) / 2 + 0.02)
        distance = max(distance, KEEP_OUT + math.hypot(size_x, size_y) / 2)
        frame = Frame((distance * math.cos(azimuth), distance * math.sin(azimuth), top), float(rng.uniform(-math.pi, math.pi)))
        hx, hy = size_x / 2, size_y / 2
        parts.append(frame.box("bin_floor", (0.0, 0.0, 0.005), (size_x, size_y, 0.01)))
        parts += [frame.box(f"bin_wall{k}", (sx * (hx - wall / 2), 0.0, wall_h / 2), (wall, size_y, wall_h)) for k, sx in enumerate((-1.0, 1.0))]
        parts += [frame.box(f"bin_wall{k + 2}", (0.0, sy * (hy - wall / 2), wall_h / 2), (size_x - 2 * wall, wall, wall_h))
                  for k, sy in enumerate((-1.0, 1.0))]
        inset = wall + 0.05
        low, high = 0.06, max(0.065, wall_h - 0.02)
        region = frame.region("bin", (-hx + inset, -hy + inset, low), (hx - inset, hy - inset, high), (0.0, 0.0, -1.0), 0.35)
        workspace = with_reachable_tasks(Workspace(name or f"bin-{seed}", tuple(mount.obstacles() + parts), tasks=(region,), robot=SCENE_ROBOT), rng)
        if workspace is not None:
            return workspace
    raise RuntimeError("could not place a reachable bin")  # pragma: no cover
