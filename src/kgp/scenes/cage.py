"""Template ``cage``: an enclosure of panels and bars in front of the robot, reached into through its openings."""

from __future__ import annotations

import math

import numpy as np

from kgp.scenes.common import SCENE_ROBOT, Frame, Mount, resolved_mount, with_reachable_tasks, within
from kgp.world.obstacles import Obstacle
from kgp.world.workspace import Workspace

#: Ranges of a real cell [m] (docs/workspaces.md, "Scene families").
DEPTH = (0.3, 0.6)
WIDTH = (0.4, 0.8)
HEIGHT = (0.35, 0.65)
NEAR = (0.3, 0.5)
PANEL = (0.01, 0.02)
AZIMUTH = math.radians(60)
TURN = math.radians(15)


def _panel(frame: Frame, name: str, axis: int, at: float, span_u: tuple[float, float], span_v: tuple[float, float],
           thick: float, window: tuple[float, float, float, float] | None) -> list[Obstacle]:
    """A flat panel across axis ``axis`` (0: x, 1: y, 2: z) at ``at``, spanning ``span_u`` x ``span_v`` over the other
    two axes in order; with ``window`` (u0, u1, v0, v1) the four boards around that opening instead."""
    others = [k for k in range(3) if k != axis]

    def board(label: str, u0: float, u1: float, v0: float, v1: float) -> Obstacle:
        center, size = [0.0] * 3, [0.0] * 3
        center[axis], size[axis] = at, thick
        center[others[0]], size[others[0]] = (u0 + u1) / 2, u1 - u0
        center[others[1]], size[others[1]] = (v0 + v1) / 2, v1 - v0
        return frame.box(f"{name}{label}", center, size)

    (a0, a1), (b0, b1) = span_u, span_v
    if window is None:
        return [board("", a0, a1, b0, b1)]
    u0, u1, v0, v1 = window
    boards = [(a0, u0, b0, b1), (u1, a1, b0, b1), (u0, u1, b0, v0), (u0, u1, v1, b1)]
    return [board(f"_{k}", *b) for k, b in enumerate(boards) if b[1] - b[0] > 0.005 and b[3] - b[2] > 0.005]


def _bars(frame: Frame, name: str, axis: int, at: float, span_u: tuple[float, float], height: tuple[float, float],
          spacing: float) -> list[Obstacle]:
    """Vertical bars 0.02 m square across an open side (axis 0: a side facing x, 1: facing y), ``spacing`` apart."""
    a0, a1 = span_u
    count = max(1, int((a1 - a0) / spacing))
    offsets = [a0 + (a1 - a0) * (k + 1) / (count + 1) for k in range(count)]
    z = (height[0] + height[1]) / 2
    out = []
    for k, u in enumerate(offsets):
        center = (at, u, z) if axis == 0 else (u, at, z)
        out.append(frame.box(f"{name}_bar{k}", center, (0.02, 0.02, height[1] - height[0])))
    return out


def cage(seed: int, name: str | None = None, mount: Mount | str | None = None) -> Workspace:
    """An enclosure 0.3-0.6 m deep, 0.4-0.8 m wide, 0.35-0.65 m high, its near side 0.3-0.5 m from the base axis at
    up to +-60 deg, turned up to +-15 deg, standing on a board 0.3 m below to 0.15 m above the base's top face
    (on the robot's table or a stand of its own). Of its five sides (near, left, right, far, top) 3-5 are
    panels 0.01-0.02 m thick, the rest rows of bars 0.1-0.2 m apart; the near side is always a panel with a
    window (0.22-0.4 m wide, 0.18-0.35 m high) the arm must pass, other panels have one for half the seeds.
    Task region: inside, 0.06 m from the walls, approached horizontally through the near side."""
    rng = np.random.default_rng([seed, 0xCA6E])
    mount = resolved_mount(mount, rng)
    for _attempt in range(100):
        depth, width, height, thick = within(*DEPTH, rng), within(*WIDTH, rng), within(*HEIGHT, rng), within(*PANEL, rng)
        floor = within(0.0, 0.15, rng) if mount.kind == "table" else within(-0.3, 0.15, rng)
        frame = Frame.facing(within(*NEAR, rng), rng.uniform(-AZIMUTH, AZIMUTH), rng.uniform(-TURN, TURN), floor)
        parts: list[Obstacle] = [frame.box("cage_floor", (depth / 2, 0.0, -0.01), (depth + 2 * thick, width + 2 * thick, 0.02))]
        if floor - mount.ground > 0.05:
            parts.append(frame.box("cage_stand", (depth / 2, 0.0, (mount.ground - floor) / 2 - 0.01),
                                   (depth * 0.6, width * 0.6, floor - mount.ground - 0.02)))
        panels = int(rng.integers(3, 6))
        closed = {"near"} | set(rng.choice(["left", "right", "far", "top"], size=panels - 1, replace=False).tolist())
        win_w, win_h = within(0.22, min(0.4, width - 0.06), rng), within(0.18, min(0.35, height - 0.06), rng)
        cy, cz = within(-(width - win_w) / 2 + 0.03, (width - win_w) / 2 - 0.03, rng), within(0.03 + win_h / 2, height - 0.03 - win_h / 2, rng)
        ys, zs, xs = (-width / 2, width / 2), (0.0, height), (0.0, depth)
        parts += _panel(frame, "near", 0, -thick / 2, ys, zs, thick, (cy - win_w / 2, cy + win_w / 2, cz - win_h / 2, cz + win_h / 2))
        spacing = within(0.1, 0.2, rng)
        sides = {"left": (1, -width / 2 - thick / 2, xs), "right": (1, width / 2 + thick / 2, xs), "far": (0, depth + thick / 2, ys)}
        for side, (axis, at, span) in sides.items():
            if side in closed:
                window = None if rng.random() < 0.5 else _window(rng, span, zs)
                parts += _panel(frame, side, axis, at, span, zs, thick, window)
            else:
                parts += _bars(frame, side, axis, at, span, zs, spacing)
        if "top" in closed:
            parts += _panel(frame, "top", 2, height + thick / 2, xs, ys, thick, None if rng.random() < 0.5 else _window(rng, xs, ys))
        else:
            parts += [frame.box(f"top_bar{k}", (depth * (k + 1) / 3, 0.0, height + 0.01), (0.02, width, 0.02)) for k in range(2)]
        region = frame.region("in_cage", (0.06, -width / 2 + 0.06, 0.06), (depth - 0.06, width / 2 - 0.06, height - 0.06),
                              (1.0, 0.0, 0.0), 0.5)
        workspace = with_reachable_tasks(Workspace(name or f"cage-{seed}", tuple(mount.obstacles() + parts), tasks=(region,), robot=SCENE_ROBOT), rng)
        if workspace is not None:
            return workspace
    raise RuntimeError("could not place a reachable cage")  # pragma: no cover


def _window(rng: np.random.Generator, span_u: tuple[float, float], span_v: tuple[float, float]) -> tuple[float, float, float, float]:
    """An opening of 40-70% of a panel's extent each way, anywhere on it."""
    (a0, a1), (b0, b1) = span_u, span_v
    wu, wv = (a1 - a0) * rng.uniform(0.4, 0.7), (b1 - b0) * rng.uniform(0.4, 0.7)
    u0, v0 = rng.uniform(a0 + 0.02, a1 - 0.02 - wu), rng.uniform(b0 + 0.02, b1 - 0.02 - wv)
    return (u0, u0 + wu, v0, v0 + wv)
