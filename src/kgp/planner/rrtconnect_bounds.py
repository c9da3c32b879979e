"""The bounds that let :func:`kgp.planner.rrtconnect_kernel.swept` prove stretches of a motion free: how far any
point of a capsule's segment can move per radian of each joint, alone and relative to what it is tested
against. Computed once per scene from its packed arrays (Python; the kernels read the tables)."""

from __future__ import annotations

import numpy as np

from kgp.collision import CollisionChecker
from kgp.geometry.kernels import BALL
from kgp.planner.rrtconnect_clearance import pair_floor

#: The rate of a pair no motion inside the limits can bring into contact (:func:`_never_touching`): every column
#: negative, so its rate over any motion is; :func:`kgp.planner.rrtconnect_clearance.clear_steps` skips it.
NEVER = -1.0
#: Grid step [rad] of :func:`_never_touching`'s scan of one joint's range.
SCAN_STEP = 5e-3
#: How far apart [m] a pair must stay over the scan, after what it can close in between samples.
SCAN_MARGIN = 1e-6
#: The most [m] the joints other than the scanned one may move a scanned pair (rounding-size levers: a segment
#: that lies on a joint's axis up to the last digits); a pair that more joints move is not scanned.
SCAN_OTHERS = 1e-6

_KEPT: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def segment_levers(scene: tuple, dof: int) -> np.ndarray:
    """How far [m] any point of each capsule's *segment* can move per unit of each joint value, (C, dof), from a
    Scene's packed chain (``scene[0]``, ``scene[1]``) and capsules (``scene[3]``, ``scene[4]``).

    :meth:`kgp.geometry.scene.Scene._levers`'s bound without the radius (a capsule is its segment grown by
    the radius, which no motion changes), and for the joint that turns the capsule's own link the ends'
    distance from its axis (the wrist's capsules lie along their joints' axes and hardly move when they turn).
    Up the chain: the ends' distance from the link origin plus every joint offset on the way."""
    chain_int, chain, capsules, capsule_link = scene[0], scene[1], scene[3], scene[4]
    joint_of_child = {int(chain_int[k, 1]): k for k in range(len(chain_int))}
    levers = np.zeros((len(capsules), dof))
    for c in range(len(capsules)):
        ends = capsules[c, 0:6].reshape(2, 3)
        link, reach, own = int(capsule_link[c]), float(np.max(np.linalg.norm(ends, axis=1))), True
        while link in joint_of_child:
            k = joint_of_child[link]
            kind, index = int(chain_int[k, 2]), int(chain_int[k, 3])
            if index >= 0:
                axis = chain[k, 12:15] / np.linalg.norm(chain[k, 12:15])
                across = float(np.max(np.linalg.norm(ends - np.outer(ends @ axis, axis), axis=1)))
                levers[c, index] = 1.0 if kind == 2 else (across if own else reach)
            own = False  # the ends are in the own joint's frame only (a fixed joint first: the chain bound after it)
            reach += float(np.linalg.norm(chain[k, 9:12]))
            link = int(chain_int[k, 0])
    return levers


def levers(checker: CollisionChecker, scene: tuple) -> tuple[np.ndarray, np.ndarray]:
    """The capsules' segment levers (C, dof) [m/rad] (:func:`segment_levers`), then (P + Q, dof): each self pair's
    (the lever of the capsule a joint moves where it moves one capsule of the pair and not the other, 0 where it
    moves both or neither: the pair's distance does not change then) and each round-shape pair's (its capsule's,
    0 for a first joint that turns about the shape, :func:`_axial_shapes`). Kept per backend scene (built once).

    A chain with a prismatic joint gets empty tables (0, dof), which turn the proofs off (every state is
    checked): its travel moves the points after it away from the revolute joints above, and the chain
    bound does not count that."""
    key = checker.kernel_levers()  # the scene's own table: one object per backend
    kept = _KEPT.get(id(key))
    if kept is None or kept[0] is not key:
        if np.any(scene[0][:, 2] == 2):
            empty = np.zeros((0, checker.robot.dof))
            kept = _KEPT[id(key)] = (key, empty, empty)
            return kept[1], kept[2]
        table = segment_levers(scene, checker.robot.dof)
        pairs = scene[6]
        moves = key > 0  # which joints move which capsule (the chain's table; a segment on its axis has lever 0)
        first, second = pairs[:, 0], pairs[:, 1]
        relative = np.where(moves[first] & ~moves[second], table[first], 0.0) + np.where(
            moves[second] & ~moves[first], table[second], 0.0)
        turning = table[scene[8][:, 1]].copy()
        axial = _axial_shapes(scene)
        turning[axial[scene[8][:, 0]], 0] = 0.0
        relative, turning = (np.where(_never_touching(checker, scene, rows, shapes)[:, None], NEVER, rows)
                             for rows, shapes in ((relative, False), (turning, True)))
        kept = _KEPT[id(key)] = (key, np.ascontiguousarray(table), np.ascontiguousarray(np.vstack([relative, turning])))
    return kept[1], kept[2]


def _axial_shapes(scene: tuple) -> np.ndarray:
    """Which round shapes (``scene[7]``) turning the first joint leaves where they are relative to the arm: a
    cylinder on the joint's axis (the base housing), a ball centred on it; (Y,) bool. The first joint's axis
    is fixed in the world (its parent is the root), so such a shape's distance to any capsule ignores it."""
    chain_int, chain, base, shapes = scene[0], scene[1], scene[2], scene[7]
    if not len(chain_int) or chain_int[0, 0] != 0 or chain_int[0, 2] != 1 or chain_int[0, 3] != 0:
        return np.zeros(len(shapes), dtype=bool)
    turn, origin = base[:9].reshape(3, 3), chain[0, :9].reshape(3, 3)
    axis = turn @ origin @ chain[0, 12:15]
    axis /= np.linalg.norm(axis)
    point = base[9:12] + turn @ chain[0, 9:12]
    offset = shapes[:, 0:3] - point
    off_axis = np.linalg.norm(offset - np.outer(offset @ axis, axis), axis=1)
    along = np.linalg.norm(np.cross(shapes[:, 3:6], axis), axis=1)
    return (off_axis < 1e-12) & ((shapes[:, 15] == BALL) | (along < 1e-12))


def _never_touching(checker: CollisionChecker, scene: tuple, rates: np.ndarray, round_shapes: bool) -> np.ndarray:
    """Which pairs no motion inside the limits can bring into contact, (P,) bool for the self pairs (``scene[6]``), or
    with ``round_shapes`` (Q,) for the round-shape pairs (``scene[8]``): pairs that one joint alone moves relative to
    each other (one column of their ``rates`` above rounding), scanned over that joint's whole range every
    :data:`SCAN_STEP` and found farther apart than their radii by :data:`SCAN_MARGIN` after what they can close in
    between two samples (the rate x half a step) and what the other joints can (at most :data:`SCAN_OTHERS`). Their
    rates become :data:`NEVER`: the proofs skip them (the states checked exactly still test them, as the checker does)."""
    pairs, capsules, robot, pad = (scene[8] if round_shapes else scene[6]), scene[3], checker.robot, scene[11]
    lower, upper = (np.ascontiguousarray(v, dtype=float) for v in (robot.lower, robot.upper))
    work = (np.empty((scene[12], 3, 3)), np.empty((scene[12], 3)), np.empty((len(capsules), 4, 3)))
    never = np.zeros(len(pairs), dtype=bool)
    for p, (first, second) in enumerate(pairs):
        joint = int(np.argmax(rates[p]))
        # the other joints are held at 0 in the scan: away from it they move the pair by at most their rate x |q|
        others = float(np.sum(np.delete(rates[p] * np.maximum(np.abs(lower), np.abs(upper)), joint)))
        if not (rates[p, joint] > 0 and others < SCAN_OTHERS and np.isfinite(upper[joint] - lower[joint])):
            continue
        samples = max(2, int(np.ceil((upper[joint] - lower[joint]) / SCAN_STEP)) + 1)
        half = (upper[joint] - lower[joint]) / (samples - 1) / 2
        floor = pair_floor(int(first), int(second), round_shapes, joint, lower, upper, samples, work, scene)
        radii = capsules[second, 6] + (pad if round_shapes else capsules[first, 6])
        never[p] = floor - rates[p, joint] * half - others > radii + SCAN_MARGIN
    return never
