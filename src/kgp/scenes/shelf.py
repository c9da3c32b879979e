"""Template ``shelf``: a shelving unit with sides and a back, goals inside its levels."""

from __future__ import annotations

import math

import numpy as np

from kgp.scenes.common import SCENE_ROBOT, Frame, Mount, resolved_mount, with_reachable_tasks, within
from kgp.world.workspace import Workspace

#: Ranges of a real cell [m] / [rad] (docs/workspaces.md, "Scene families").
LEVELS = (2, 5)
SPACING = (0.15, 0.4)
BOARD = (0.01, 0.03)
WIDTH = (0.4, 1.0)
DEPTH = (0.25, 0.4)
FRONT = (0.3, 0.75)  # the front face's distance from the base axis
AZIMUTH = math.radians(60)
TURN = math.radians(20)


def shelf(seed: int, name: str | None = None, mount: Mount | str | None = None) -> Workspace:
    """A shelving unit of 2-5 levels, 0.15-0.4 m apart, boards 0.01-0.03 m, 0.4-1.0 m wide, 0.25-0.4 m
    deep, its front 0.3-0.75 m from the base axis at up to +-60 deg about it, turned up to +-20 deg from
    facing it; on the floor (a pedestal mount) or on the robot's table. Task regions: the front half of
    every level the arm reaches, approached horizontally into the shelf."""
    rng = np.random.default_rng([seed, 0x5E1F])
    mount = resolved_mount(mount, rng, ("pedestal",))
    for _attempt in range(100):
        levels = int(rng.integers(LEVELS[0], LEVELS[1] + 1))
        spacing, board = within(*SPACING, rng), within(*BOARD, rng)
        width, depth = within(*WIDTH, rng), within(*DEPTH, rng)
        # the unit stands on the ground, raised on feet so that some level lies within the arm's reach
        lift = within(0.0, 0.35, rng) if mount.kind == "table" else within(max(0.0, mount.height - 0.6), mount.height + 0.1, rng)
        frame = Frame.facing(within(*FRONT, rng), rng.uniform(-AZIMUTH, AZIMUTH), rng.uniform(-TURN, TURN), mount.ground + lift)
        height = levels * spacing + board
        parts = [frame.box(f"board{i}", (depth / 2, 0.0, i * spacing + board / 2), (depth, width, board)) for i in range(levels + 1)]
        parts += [frame.box(f"side{k}", (depth / 2, sign * (width + board) / 2, height / 2), (depth, board, height))
                  for k, sign in enumerate((-1.0, 1.0))]
        parts.append(frame.box("back", (depth + board / 2, 0.0, height / 2), (board, width + 2 * board, height)))
        if lift > 0.02:  # the feet: two legs under the front edge, two under the back
            parts += [frame.box(f"leg{k}", (x, y, -lift / 2), (0.03, 0.03, lift))
                      for k, (x, y) in enumerate((x, y) for x in (0.015, depth - 0.015) for y in (-width / 2 + 0.015, width / 2 - 0.015))]
        tasks = []
        for i in range(levels):
            bottom, top = i * spacing + board + 0.05, (i + 1) * spacing - 0.05
            if top - bottom < 0.005:
                bottom = top = (i + 0.5) * spacing + board / 2
            tasks.append(frame.region(f"level{i}", (0.02, -width / 2 + 0.07, bottom), (depth / 2, width / 2 - 0.07, top), (1.0, 0.0, 0.0), 0.3))
        workspace = with_reachable_tasks(Workspace(name or f"shelf-{seed}", tuple(mount.obstacles() + parts), tasks=tuple(tasks), robot=SCENE_ROBOT), rng)
        if workspace is not None:
            return workspace
    raise RuntimeError("could not place a reachable shelf")  # pragma: no cover
