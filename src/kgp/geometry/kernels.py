"""Batched validity of configurations and motions (numba), on the packed arrays of a :class:`~kgp.geometry.scene.Scene`.

One configuration: forward kinematics of the URDF tree, the capsules' world
segments, then the tests in the order that rejects most colliding states
soonest (boxes, the worker's arm, self pairs, the round shapes: the base's static
cylinders and the workspace's cylinders and spheres); each
pair first passes a bounding-box test and the first contact ends the check.

Packed arrays (all float64 unless said):
    joints_int (J, 5) int64: parent link, child link, kind (0 fixed, 1 revolute, 2 prismatic), joint value index,
        1 where the origin's rotation is exactly the identity (its product is skipped), else 0. The collision
        kernels get only the joints that move a capsule (a Scene's ``chain``).
    joints (J, 15): origin rotation (9, row-major), origin translation (3), axis (3).
    base (12): the root link's world rotation (9) and translation (3).
    capsules (C, 8): p0 (3), p1 (3) in the link frame, radius, bounding radius (half length + radius).
    capsule_link (C,) int64; moving (C,) bool (not on the root link: tested against boxes and the arm).
    pairs (P, 2) int64: capsule pairs of the self-collision test.
    cylinders (Y, 16): the round shapes: world centre (3), unit axis (3), half length, radius, bounding radius,
        world bounding box (lower 3, upper 3), kind (0 a solid cylinder, 1 a ball: axis and half length unused).
        The root link's cylinders come first, then the workspace's cylinders and spheres.
    cylinder_pairs (Q, 2) int64: (round shape, capsule) pairs tested.
    boxes (K, 22): centre (3), rotation box -> world (9, row-major), half extents (3), bounding radius,
        world bounding box (lower 3, upper 3).
    human (H, 13): world segment ends (3 + 3), radius, the segment's bounding box (lower 3, upper 3).
    pad: added to the capsule radii against boxes and round shapes [m] (0 for the checker; pybullet's margin when mimicking it).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from kgp.geometry.primitives import (
    segment_box_depth,
    segment_box_sq,
    segment_cylinder_depth,
    segment_cylinder_sq,
    segment_point_sq,
    segment_segment_sq,
    sin_cos,
)

#: ``cylinders[y, 15]`` of a ball (a sphere obstacle).
BALL = 1.0


@njit(cache=True, inline="always")
def forward(qs, row, joints_int, joints, base, rotations, translations) -> None:
    """World frames of every link at configuration ``qs[row]`` into ``rotations`` (L, 3, 3) and ``translations`` (L, 3).

    Each frame is composed in local scalars and stored once: with the arrays
    written inside the loop the compiler must reload them after every store.
    """
    for i in range(3):
        for j in range(3):
            rotations[0, i, j] = base[3 * i + j]
        translations[0, i] = base[9 + i]
    for k in range(joints_int.shape[0]):
        parent, child, kind = joints_int[k, 0], joints_int[k, 1], joints_int[k, 2]
        p00, p01, p02 = rotations[parent, 0, 0], rotations[parent, 0, 1], rotations[parent, 0, 2]
        p10, p11, p12 = rotations[parent, 1, 0], rotations[parent, 1, 1], rotations[parent, 1, 2]
        p20, p21, p22 = rotations[parent, 2, 0], rotations[parent, 2, 1], rotations[parent, 2, 2]
        ox, oy, oz = joints[k, 9], joints[k, 10], joints[k, 11]
        # the parent's frame composed with the joint's origin (an identity rotation, as most URDF origins are,
        # composes to the parent's own: the product would give the same values, 1 x p + 0 x q = p)
        if joints_int[k, 4] == 1:
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = p00, p01, p02, p10, p11, p12, p20, p21, p22
        else:
            o00, o01, o02, o10, o11, o12, o20, o21, o22 = (joints[k, 0], joints[k, 1], joints[k, 2], joints[k, 3],
                                                           joints[k, 4], joints[k, 5], joints[k, 6], joints[k, 7], joints[k, 8])
            r00, r01, r02 = p00 * o00 + p01 * o10 + p02 * o20, p00 * o01 + p01 * o11 + p02 * o21, p00 * o02 + p01 * o12 + p02 * o22
            r10, r11, r12 = p10 * o00 + p11 * o10 + p12 * o20, p10 * o01 + p11 * o11 + p12 * o21, p10 * o02 + p11 * o12 + p12 * o22
            r20, r21, r22 = p20 * o00 + p21 * o10 + p22 * o20, p20 * o01 + p21 * o11 + p22 * o21, p20 * o02 + p21 * o12 + p22 * o22
        tx = p00 * ox + p01 * oy + p02 * oz + translations[parent, 0]
        ty = p10 * ox + p11 * oy + p12 * oz + translations[parent, 1]
        tz = p20 * ox + p21 * oy + p22 * oz + translations[parent, 2]
        if kind != 0:
            value = qs[row, joints_int[k, 3]]
            x, y, z = joints[k, 12], joints[k, 13], joints[k, 14]
            if kind == 2:
                tx += value * (r00 * x + r01 * y + r02 * z)
                ty += value * (r10 * x + r11 * y + r12 * z)
                tz += value * (r20 * x + r21 * y + r22 * z)
            else:
                s, c = sin_cos(value)
                if x == 0.0 and y == 0.0 and z == 1.0:  # the common case: a turn about the joint frame's z
                    r00, r01 = r00 * c + r01 * s, r01 * c - r00 * s
                    r10, r11 = r10 * c + r11 * s, r11 * c - r10 * s
                    r20, r21 = r20 * c + r21 * s, r21 * c - r20 * s
                else:
                    v = 1.0 - c  # Rodrigues' rotation about (x, y, z)
                    a00, a01, a02 = c + x * x * v, x * y * v - z * s, x * z * v + y * s
                    a10, a11, a12 = y * x * v + z * s, c + y * y * v, y * z * v - x * s
                    a20, a21, a22 = z * x * v - y * s, z * y * v + x * s, c + z * z * v
                    r00, r01, r02 = r00 * a00 + r01 * a10 + r02 * a20, r00 * a01 + r01 * a11 + r02 * a21, r00 * a02 + r01 * a12 + r02 * a22
                    r10, r11, r12 = r10 * a00 + r11 * a10 + r12 * a20, r10 * a01 + r11 * a11 + r12 * a21, r10 * a02 + r11 * a12 + r12 * a22
                    r20, r21, r22 = r20 * a00 + r21 * a10 + r22 * a20, r20 * a01 + r21 * a11 + r22 * a21, r20 * a02 + r21 * a12 + r22 * a22
        rotations[child, 0, 0], rotations[child, 0, 1], rotations[child, 0, 2] = r00, r01, r02
        rotations[child, 1, 0], rotations[child, 1, 1], rotations[child, 1, 2] = r10, r11, r12
        rotations[child, 2, 0], rotations[child, 2, 1], rotations[child, 2, 2] = r20, r21, r22
        translations[child, 0], translations[child, 1], translations[child, 2] = tx, ty, tz


@njit(cache=True, inline="always")
def capsule_segments(qs, row, joints_int, joints, base, capsules, capsule_link, rotations, translations, ends) -> None:
    """World segment ends of every capsule at configuration ``qs[row]`` into ``ends`` (C, 4, 3): rows 0 and 1
    the ends, rows 2 and 3 the lower and upper corner of the segment's bounding box."""
    forward(qs, row, joints_int, joints, base, rotations, translations)
    for c in range(capsules.shape[0]):
        link = capsule_link[c]
        r00, r01, r02 = rotations[link, 0, 0], rotations[link, 0, 1], rotations[link, 0, 2]
        r10, r11, r12 = rotations[link, 1, 0], rotations[link, 1, 1], rotations[link, 1, 2]
        r20, r21, r22 = rotations[link, 2, 0], rotations[link, 2, 1], rotations[link, 2, 2]
        tx, ty, tz = translations[link, 0], translations[link, 1], translations[link, 2]
        # both ends and their box from local values, stored once: the compiler cannot tell that ``ends`` is
        # not ``capsules`` or a frame, so anything read back from ``ends`` would wait for the stores
        x, y, z = capsules[c, 0], capsules[c, 1], capsules[c, 2]
        a0, a1, a2 = r00 * x + r01 * y + r02 * z + tx, r10 * x + r11 * y + r12 * z + ty, r20 * x + r21 * y + r22 * z + tz
        x, y, z = capsules[c, 3], capsules[c, 4], capsules[c, 5]
        b0, b1, b2 = r00 * x + r01 * y + r02 * z + tx, r10 * x + r11 * y + r12 * z + ty, r20 * x + r21 * y + r22 * z + tz
        ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2] = a0, a1, a2
        ends[c, 1, 0], ends[c, 1, 1], ends[c, 1, 2] = b0, b1, b2
        ends[c, 2, 0], ends[c, 2, 1], ends[c, 2, 2] = min(a0, b0), min(a1, b1), min(a2, b2)  # the segment's box,
        ends[c, 3, 0], ends[c, 3, 1], ends[c, 3, 2] = max(a0, b0), max(a1, b1), max(a2, b2)  # for the broad phase


@njit(cache=True, inline="always")
def _overlap(ends, c, reach, table, k, first) -> bool:
    """Whether capsule ``c``'s segment box grown by ``reach`` overlaps the box ``table[k, first:first + 6]`` (lower, upper
    corner). Rows are indexed, never sliced: a slice is a new array object, reference-counted, and costs more than the test."""
    return (ends[c, 2, 0] - reach <= table[k, first + 3] and ends[c, 3, 0] + reach >= table[k, first]
            and ends[c, 2, 1] - reach <= table[k, first + 4] and ends[c, 3, 1] + reach >= table[k, first + 1]
            and ends[c, 2, 2] - reach <= table[k, first + 5] and ends[c, 3, 2] + reach >= table[k, first + 2])


@njit(cache=True, inline="always")
def _capsules_overlap(ends, c, d, reach) -> bool:
    """Whether the segment boxes of capsules ``c`` and ``d`` come within ``reach`` of each other."""
    return (ends[c, 2, 0] - reach <= ends[d, 3, 0] and ends[c, 3, 0] + reach >= ends[d, 2, 0]
            and ends[c, 2, 1] - reach <= ends[d, 3, 1] and ends[c, 3, 1] + reach >= ends[d, 2, 1]
            and ends[c, 2, 2] - reach <= ends[d, 3, 2] and ends[c, 3, 2] + reach >= ends[d, 2, 2])


@njit(cache=True)
def _to_box(ends, c, e, boxes, k):
    """End ``e`` of capsule ``c`` in the frame of box ``k``."""
    x, y, z = ends[c, e, 0] - boxes[k, 0], ends[c, e, 1] - boxes[k, 1], ends[c, e, 2] - boxes[k, 2]
    return (boxes[k, 3] * x + boxes[k, 6] * y + boxes[k, 9] * z, boxes[k, 4] * x + boxes[k, 7] * y + boxes[k, 10] * z,
            boxes[k, 5] * x + boxes[k, 8] * y + boxes[k, 11] * z)


@njit(cache=True)
def _box_sq(ends, c, boxes, k) -> float:
    """Squared distance from capsule ``c``'s segment to box ``k``."""
    a0, a1, a2 = _to_box(ends, c, 0, boxes, k)
    b0, b1, b2 = _to_box(ends, c, 1, boxes, k)
    return segment_box_sq(a0, a1, a2, b0, b1, b2, boxes[k, 12], boxes[k, 13], boxes[k, 14])


@njit(cache=True)
def _point_to_box(x, y, z, boxes, k):
    """The world point (x, y, z) in the frame of box ``k``."""
    x, y, z = x - boxes[k, 0], y - boxes[k, 1], z - boxes[k, 2]
    return (boxes[k, 3] * x + boxes[k, 6] * y + boxes[k, 9] * z, boxes[k, 4] * x + boxes[k, 7] * y + boxes[k, 10] * z,
            boxes[k, 5] * x + boxes[k, 8] * y + boxes[k, 11] * z)


@njit(cache=True)
def _box_hit_at(a0, a1, a2, b0, b1, b2, boxes, k, radius) -> bool:
    """Whether the world segment ``a``-``b`` comes within ``radius`` of box ``k`` (distance <= radius)."""
    u0, u1, u2 = _point_to_box(a0, a1, a2, boxes, k)
    v0, v1, v2 = _point_to_box(b0, b1, b2, boxes, k)
    h0, h1, h2 = boxes[k, 12], boxes[k, 13], boxes[k, 14]
    # both ends beyond the same face plane by more than the radius: apart
    if (u0 > h0 + radius and v0 > h0 + radius) or (u0 < -h0 - radius and v0 < -h0 - radius):
        return False
    if (u1 > h1 + radius and v1 > h1 + radius) or (u1 < -h1 - radius and v1 < -h1 - radius):
        return False
    if (u2 > h2 + radius and v2 > h2 + radius) or (u2 < -h2 - radius and v2 < -h2 - radius):
        return False
    return segment_box_sq(u0, u1, u2, v0, v1, v2, h0, h1, h2) <= radius * radius


@njit(cache=True)
def _segments_sq(ends, c, d) -> float:
    return segment_segment_sq(ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2], ends[c, 1, 0], ends[c, 1, 1], ends[c, 1, 2],
                              ends[d, 0, 0], ends[d, 0, 1], ends[d, 0, 2], ends[d, 1, 0], ends[d, 1, 1], ends[d, 1, 2])


@njit(cache=True)
def round_sq(ends, c, cylinders, y, enough, apart=math.inf) -> float:
    """Squared distance [m^2] from capsule ``c``'s segment to the solid round shape ``y`` (0 if it enters it);
    a cylinder's search may stop once a value <= ``enough`` is seen (-1: the exact minimum) or a lower bound
    > ``apart`` is proved (inf: the exact minimum)."""
    if cylinders[y, 15] == BALL:
        gap = math.sqrt(segment_point_sq(ends[c, 0], ends[c, 1], cylinders[y, 0:3])) - cylinders[y, 7]
        return gap * gap if gap > 0.0 else 0.0
    return segment_cylinder_sq(ends[c, 0], ends[c, 1], cylinders[y, 0:3], cylinders[y, 3:6], cylinders[y, 6], cylinders[y, 7], enough, apart)


@njit(cache=True)
def round_depth(ends, c, cylinders, y) -> float:
    """How deep [m] capsule ``c``'s segment's deepest point lies in round shape ``y`` (< 0 inside; > 0 outside,
    but then :func:`round_sq` is the exact distance)."""
    if cylinders[y, 15] == BALL:
        return math.sqrt(segment_point_sq(ends[c, 0], ends[c, 1], cylinders[y, 0:3])) - cylinders[y, 7]
    return segment_cylinder_depth(ends[c, 0], ends[c, 1], cylinders[y, 0:3], cylinders[y, 3:6], cylinders[y, 6], cylinders[y, 7])


@njit(cache=True, inline="always")
def free_at(ends, capsules, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad) -> bool:
    """Whether capsules at ``ends`` (C, 4, 3) touch nothing (every signed distance > 0).

    Broad phase: the bounding boxes (the capsule's segment box grown by the
    radii against a box's, a round shape's or another segment's box); only
    overlapping pairs get the exact distance.
    """
    count = capsules.shape[0]
    for c in range(count):
        if not moving[c]:
            continue
        radius = capsules[c, 6] + pad
        # the capsule in local values for all the boxes (see capsule_segments)
        lo0, lo1, lo2 = ends[c, 2, 0] - radius, ends[c, 2, 1] - radius, ends[c, 2, 2] - radius
        hi0, hi1, hi2 = ends[c, 3, 0] + radius, ends[c, 3, 1] + radius, ends[c, 3, 2] + radius
        a0, a1, a2, b0, b1, b2 = ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2], ends[c, 1, 0], ends[c, 1, 1], ends[c, 1, 2]
        for k in range(boxes.shape[0]):
            if (lo0 <= boxes[k, 19] and hi0 >= boxes[k, 16] and lo1 <= boxes[k, 20] and hi1 >= boxes[k, 17]
                    and lo2 <= boxes[k, 21] and hi2 >= boxes[k, 18]) and _box_hit_at(a0, a1, a2, b0, b1, b2, boxes, k, radius):
                return False
    for c in range(count):
        if not moving[c]:
            continue
        for k in range(human.shape[0]):
            reach = capsules[c, 6] + human[k, 6]
            if _overlap(ends, c, reach, human, k, 7):
                sq = segment_segment_sq(ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2], ends[c, 1, 0], ends[c, 1, 1], ends[c, 1, 2],
                                        human[k, 0], human[k, 1], human[k, 2], human[k, 3], human[k, 4], human[k, 5])
                if sq <= reach * reach:
                    return False
    for p in range(pairs.shape[0]):
        c, d = pairs[p, 0], pairs[p, 1]
        reach = capsules[c, 6] + capsules[d, 6]
        if _capsules_overlap(ends, c, d, reach) and _segments_sq(ends, c, d) <= reach * reach:
            return False
    for p in range(cylinder_pairs.shape[0]):
        y, c = cylinder_pairs[p, 0], cylinder_pairs[p, 1]
        radius = capsules[c, 6] + pad
        if _overlap(ends, c, radius, cylinders, y, 9):  # only near the shape are its rows sliced
            if round_sq(ends, c, cylinders, y, radius * radius, radius * radius) <= radius * radius:
                return False
    return True


@njit(cache=True, inline="always")
def _within(qs, b, limits) -> bool:
    """Whether configuration ``qs[b]`` is finite and within ``limits`` (2, dof) (lower, upper; NaN fails)."""
    for j in range(qs.shape[1]):
        v = qs[b, j]
        if not (limits[0, j] <= v <= limits[1, j] and v - v == 0.0):
            return False
    return True


@njit(cache=True)
def _valid_range(qs, first, last, limits, joints_int, joints, base, capsules, capsule_link, moving, pairs,
                 cylinders, cylinder_pairs, boxes, human, pad, links, out) -> int:
    rotations = np.empty((links, 3, 3))
    translations = np.empty((links, 3))
    ends = np.empty((capsules.shape[0], 4, 3))
    checked = 0
    for b in range(first, last):
        if not _within(qs, b, limits):
            out[b] = False
            continue
        checked += 1
        capsule_segments(qs, b, joints_int, joints, base, capsules, capsule_link, rotations, translations, ends)
        out[b] = free_at(ends, capsules, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad)
    return checked


@njit(cache=True)
def valid_serial(qs, limits, joints_int, joints, base, capsules, capsule_link, moving, pairs, cylinders, cylinder_pairs,
                 boxes, human, pad, links, out) -> int:
    """``out[b]`` = configuration ``qs[b]`` (B, dof) is finite, within ``limits`` (2, dof) (lower, upper) and
    collision-free; one thread. Returns how many were within the limits (and so checked)."""
    return _valid_range(qs, 0, qs.shape[0], limits, joints_int, joints, base, capsules, capsule_link, moving, pairs,
                        cylinders, cylinder_pairs, boxes, human, pad, links, out)


@njit(cache=True)
def valid_one(q, limits, joints_int, joints, base, capsules, capsule_link, moving, pairs, cylinders, cylinder_pairs,
              boxes, human, pad, links) -> int:
    """One configuration ``q`` (dof,) as :meth:`kgp.collision.CollisionChecker.is_valid` asks (OMPL's state
    validity: one state per call): 0 if it is not finite or outside ``limits``, 1 if free, -1 if not."""
    out = np.empty(1, dtype=np.bool_)
    if valid_serial(q.reshape(1, q.shape[0]), limits, joints_int, joints, base, capsules, capsule_link, moving, pairs,
                    cylinders, cylinder_pairs, boxes, human, pad, links, out) == 0:
        return 0
    return 1 if out[0] else -1


@njit(cache=True, parallel=True)
def valid_parallel(qs, limits, joints_int, joints, base, capsules, capsule_link, moving, pairs, cylinders, cylinder_pairs,
                   boxes, human, pad, links, out, chunks) -> int:
    """:func:`valid_serial` with the batch split into ``chunks`` parts over numba's threads; with one thread
    (:func:`kgp.geometry.scene._alone`) the serial work, faster per state than :func:`valid_serial`."""
    count = qs.shape[0]
    size = (count + chunks - 1) // chunks
    checked = 0
    for k in prange(chunks):
        first = k * size
        last = min(count, first + size)
        if first < last:
            checked += _valid_range(qs, first, last, limits, joints_int, joints, base, capsules, capsule_link, moving,
                                    pairs, cylinders, cylinder_pairs, boxes, human, pad, links, out)
    return checked


@njit(cache=True)
def signed_distances(ends, capsules, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad,
                     to_boxes, to_human, self_pairs, to_cylinders) -> None:
    """Every signed distance [m] at ``ends`` (no early exit, no broad phase): capsule-box (C, K),
    capsule-arm (C, H), self pairs (P,), round-shape pairs (Q,); NaN where a pair is not tested.

    Outside a shape the value is exact; where a capsule's segment enters a
    box, cylinder or ball it is minus (radius + depth of the segment's deepest point).
    """
    for c in range(capsules.shape[0]):
        radius = capsules[c, 6] + pad
        for k in range(boxes.shape[0]):
            if not moving[c]:
                to_boxes[c, k] = np.nan
                continue
            sq = _box_sq(ends, c, boxes, k)
            if sq > 0.0:
                to_boxes[c, k] = math.sqrt(sq) - radius
            else:
                a0, a1, a2 = _to_box(ends, c, 0, boxes, k)
                b0, b1, b2 = _to_box(ends, c, 1, boxes, k)
                to_boxes[c, k] = segment_box_depth(a0, a1, a2, b0, b1, b2, boxes[k, 12], boxes[k, 13], boxes[k, 14]) - radius
        for k in range(human.shape[0]):
            if not moving[c]:
                to_human[c, k] = np.nan
                continue
            sq = segment_segment_sq(ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2], ends[c, 1, 0], ends[c, 1, 1], ends[c, 1, 2],
                                    human[k, 0], human[k, 1], human[k, 2], human[k, 3], human[k, 4], human[k, 5])
            to_human[c, k] = math.sqrt(sq) - capsules[c, 6] - human[k, 6]
    for p in range(pairs.shape[0]):
        c, d = pairs[p, 0], pairs[p, 1]
        self_pairs[p] = math.sqrt(_segments_sq(ends, c, d)) - capsules[c, 6] - capsules[d, 6]
    for p in range(cylinder_pairs.shape[0]):
        y, c = cylinder_pairs[p, 0], cylinder_pairs[p, 1]
        radius = capsules[c, 6] + pad
        sq = round_sq(ends, c, cylinders, y, -1.0)
        if sq > 0.0:
            to_cylinders[p] = math.sqrt(sq) - radius
        else:
            to_cylinders[p] = round_depth(ends, c, cylinders, y) - radius

