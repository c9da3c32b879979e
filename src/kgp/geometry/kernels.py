"""Batched validity of configurations and motions (numba), on the packed arrays of a :class:`~kgp.geometry.scene.Scene`.

One configuration: forward kinematics of the URDF tree, the capsules' world
segments, then the tests in the order that rejects most colliding states
soonest (boxes, the worker's arm, self pairs, the base's static shapes); each
pair first passes a bounding-sphere test and the first contact ends the check.

Packed arrays (all float64 unless said):
    joints_int (J, 4) int64: parent link, child link, kind (0 fixed, 1 revolute, 2 prismatic), joint value index.
    joints (J, 15): origin rotation (9, row-major), origin translation (3), axis (3).
    base (12): the root link's world rotation (9) and translation (3).
    capsules (C, 8): p0 (3), p1 (3) in the link frame, radius, bounding radius (half length + radius).
    capsule_link (C,) int64; moving (C,) bool (not on the root link: tested against boxes and the arm).
    pairs (P, 2) int64: capsule pairs of the self-collision test.
    cylinders (Y, 9): world centre (3), unit axis (3), half length, radius, bounding radius.
    cylinder_pairs (Q, 2) int64: (cylinder, capsule).
    boxes (K, 16): centre (3), rotation box -> world (9, row-major), half extents (3), bounding radius.
    human (H, 7): world segment ends (3 + 3), radius.
    pad: added to every radius [m] (0 for the checker; pybullet's box margin when mimicking it).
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
    segment_segment_sq,
)


@njit(cache=True)
def forward(q, joints_int, joints, base, rotations, translations) -> None:
    """World frames of every link into ``rotations`` (L, 3, 3) and ``translations`` (L, 3).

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
        o00, o01, o02, o10, o11, o12, o20, o21, o22 = (joints[k, 0], joints[k, 1], joints[k, 2], joints[k, 3], joints[k, 4],
                                                       joints[k, 5], joints[k, 6], joints[k, 7], joints[k, 8])
        ox, oy, oz = joints[k, 9], joints[k, 10], joints[k, 11]
        # the parent's frame composed with the joint's origin
        r00, r01, r02 = p00 * o00 + p01 * o10 + p02 * o20, p00 * o01 + p01 * o11 + p02 * o21, p00 * o02 + p01 * o12 + p02 * o22
        r10, r11, r12 = p10 * o00 + p11 * o10 + p12 * o20, p10 * o01 + p11 * o11 + p12 * o21, p10 * o02 + p11 * o12 + p12 * o22
        r20, r21, r22 = p20 * o00 + p21 * o10 + p22 * o20, p20 * o01 + p21 * o11 + p22 * o21, p20 * o02 + p21 * o12 + p22 * o22
        tx = p00 * ox + p01 * oy + p02 * oz + translations[parent, 0]
        ty = p10 * ox + p11 * oy + p12 * oz + translations[parent, 1]
        tz = p20 * ox + p21 * oy + p22 * oz + translations[parent, 2]
        if kind != 0:
            value = q[joints_int[k, 3]]
            x, y, z = joints[k, 12], joints[k, 13], joints[k, 14]
            if kind == 2:
                tx += value * (r00 * x + r01 * y + r02 * z)
                ty += value * (r10 * x + r11 * y + r12 * z)
                tz += value * (r20 * x + r21 * y + r22 * z)
            else:
                c, s = math.cos(value), math.sin(value)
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


@njit(cache=True)
def capsule_segments(q, joints_int, joints, base, capsules, capsule_link, rotations, translations, ends) -> None:
    """World segment ends (C, 2, 3) of every capsule at configuration ``q``."""
    forward(q, joints_int, joints, base, rotations, translations)
    for c in range(capsules.shape[0]):
        link = capsule_link[c]
        r00, r01, r02 = rotations[link, 0, 0], rotations[link, 0, 1], rotations[link, 0, 2]
        r10, r11, r12 = rotations[link, 1, 0], rotations[link, 1, 1], rotations[link, 1, 2]
        r20, r21, r22 = rotations[link, 2, 0], rotations[link, 2, 1], rotations[link, 2, 2]
        tx, ty, tz = translations[link, 0], translations[link, 1], translations[link, 2]
        for e in range(2):
            x, y, z = capsules[c, 3 * e], capsules[c, 3 * e + 1], capsules[c, 3 * e + 2]
            ends[c, e, 0] = r00 * x + r01 * y + r02 * z + tx
            ends[c, e, 1] = r10 * x + r11 * y + r12 * z + ty
            ends[c, e, 2] = r20 * x + r21 * y + r22 * z + tz


@njit(cache=True, inline="always")
def _near(ends, c, bound, x, y, z, other) -> bool:
    """Bounding spheres of capsule ``c`` (bound) and of something at (x, y, z) (other) overlap."""
    dx = 0.5 * (ends[c, 0, 0] + ends[c, 1, 0]) - x
    dy = 0.5 * (ends[c, 0, 1] + ends[c, 1, 1]) - y
    dz = 0.5 * (ends[c, 0, 2] + ends[c, 1, 2]) - z
    reach = bound + other
    return dx * dx + dy * dy + dz * dz <= reach * reach


@njit(cache=True)
def _box_sq(ends, c, box) -> float:
    """Squared distance from capsule ``c``'s segment to a packed box."""
    ax, ay, az = ends[c, 0, 0] - box[0], ends[c, 0, 1] - box[1], ends[c, 0, 2] - box[2]
    bx, by, bz = ends[c, 1, 0] - box[0], ends[c, 1, 1] - box[1], ends[c, 1, 2] - box[2]
    # into the box frame: the transpose of the box's rotation
    return segment_box_sq(
        box[3] * ax + box[6] * ay + box[9] * az, box[4] * ax + box[7] * ay + box[10] * az, box[5] * ax + box[8] * ay + box[11] * az,
        box[3] * bx + box[6] * by + box[9] * bz, box[4] * bx + box[7] * by + box[10] * bz, box[5] * bx + box[8] * by + box[11] * bz,
        box[12], box[13], box[14],
    )


@njit(cache=True)
def _box_hit(ends, c, box, radius) -> bool:
    """Whether capsule ``c``'s segment comes within ``radius`` of a packed box (distance <= radius)."""
    ax, ay, az = ends[c, 0, 0] - box[0], ends[c, 0, 1] - box[1], ends[c, 0, 2] - box[2]
    bx, by, bz = ends[c, 1, 0] - box[0], ends[c, 1, 1] - box[1], ends[c, 1, 2] - box[2]
    u0, v0 = box[3] * ax + box[6] * ay + box[9] * az, box[3] * bx + box[6] * by + box[9] * bz
    reach = box[12] + radius
    if (u0 > reach and v0 > reach) or (u0 < -reach and v0 < -reach):
        return False  # both ends beyond the same face plane by more than the radius
    u1, v1 = box[4] * ax + box[7] * ay + box[10] * az, box[4] * bx + box[7] * by + box[10] * bz
    reach = box[13] + radius
    if (u1 > reach and v1 > reach) or (u1 < -reach and v1 < -reach):
        return False
    u2, v2 = box[5] * ax + box[8] * ay + box[11] * az, box[5] * bx + box[8] * by + box[11] * bz
    reach = box[14] + radius
    if (u2 > reach and v2 > reach) or (u2 < -reach and v2 < -reach):
        return False
    return segment_box_sq(u0, u1, u2, v0, v1, v2, box[12], box[13], box[14]) <= radius * radius


@njit(cache=True)
def _segments_sq(ends, c, d) -> float:
    return segment_segment_sq(ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2], ends[c, 1, 0], ends[c, 1, 1], ends[c, 1, 2],
                              ends[d, 0, 0], ends[d, 0, 1], ends[d, 0, 2], ends[d, 1, 0], ends[d, 1, 1], ends[d, 1, 2])


@njit(cache=True)
def free_at(ends, capsules, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad) -> bool:
    """Whether capsules at ``ends`` (C, 2, 3) touch nothing (every signed distance > 0)."""
    count = capsules.shape[0]
    for c in range(count):
        if not moving[c]:
            continue
        radius = capsules[c, 6] + pad
        for k in range(boxes.shape[0]):
            box = boxes[k]
            if _near(ends, c, capsules[c, 7] + pad, box[0], box[1], box[2], box[15]) and _box_hit(ends, c, box, radius):
                return False
    for c in range(count):
        if not moving[c]:
            continue
        for k in range(human.shape[0]):
            arm = human[k]
            reach = capsules[c, 6] + arm[6]
            half = 0.5 * math.sqrt((arm[3] - arm[0]) ** 2 + (arm[4] - arm[1]) ** 2 + (arm[5] - arm[2]) ** 2)
            if _near(ends, c, capsules[c, 7], 0.5 * (arm[0] + arm[3]), 0.5 * (arm[1] + arm[4]), 0.5 * (arm[2] + arm[5]), half + arm[6]):
                sq = segment_segment_sq(ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2], ends[c, 1, 0], ends[c, 1, 1], ends[c, 1, 2],
                                        arm[0], arm[1], arm[2], arm[3], arm[4], arm[5])
                if sq <= reach * reach:
                    return False
    for p in range(pairs.shape[0]):
        c, d = pairs[p, 0], pairs[p, 1]
        cx = 0.5 * (ends[d, 0, 0] + ends[d, 1, 0])
        cy = 0.5 * (ends[d, 0, 1] + ends[d, 1, 1])
        cz = 0.5 * (ends[d, 0, 2] + ends[d, 1, 2])
        if _near(ends, c, capsules[c, 7], cx, cy, cz, capsules[d, 7]):
            reach = capsules[c, 6] + capsules[d, 6]
            if _segments_sq(ends, c, d) <= reach * reach:
                return False
    for p in range(cylinder_pairs.shape[0]):
        y, c = cylinder_pairs[p, 0], cylinder_pairs[p, 1]
        cylinder = cylinders[y]
        if _near(ends, c, capsules[c, 7] + pad, cylinder[0], cylinder[1], cylinder[2], cylinder[8]):
            radius = capsules[c, 6] + pad
            if segment_cylinder_sq(ends[c, 0], ends[c, 1], cylinder[0:3], cylinder[3:6], cylinder[6], cylinder[7], radius * radius) <= radius * radius:
                return False
    return True


@njit(cache=True)
def _valid_range(qs, first, last, joints_int, joints, base, capsules, capsule_link, moving, pairs,
                 cylinders, cylinder_pairs, boxes, human, pad, links, out) -> None:
    rotations = np.empty((links, 3, 3))
    translations = np.empty((links, 3))
    ends = np.empty((capsules.shape[0], 2, 3))
    for b in range(first, last):
        capsule_segments(qs[b], joints_int, joints, base, capsules, capsule_link, rotations, translations, ends)
        out[b] = free_at(ends, capsules, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad)


@njit(cache=True)
def valid_serial(qs, joints_int, joints, base, capsules, capsule_link, moving, pairs, cylinders, cylinder_pairs,
                 boxes, human, pad, links, out) -> None:
    """``out[b]`` = configuration ``qs[b]`` (B, dof) is collision-free; one thread."""
    _valid_range(qs, 0, qs.shape[0], joints_int, joints, base, capsules, capsule_link, moving, pairs,
                 cylinders, cylinder_pairs, boxes, human, pad, links, out)


@njit(cache=True, parallel=True)
def valid_parallel(qs, joints_int, joints, base, capsules, capsule_link, moving, pairs, cylinders, cylinder_pairs,
                   boxes, human, pad, links, out, chunks) -> None:
    """:func:`valid_serial` with the batch split into ``chunks`` parts over numba's threads."""
    count = qs.shape[0]
    size = (count + chunks - 1) // chunks
    for k in prange(chunks):
        first = k * size
        last = min(count, first + size)
        if first < last:
            _valid_range(qs, first, last, joints_int, joints, base, capsules, capsule_link, moving, pairs,
                         cylinders, cylinder_pairs, boxes, human, pad, links, out)


@njit(cache=True)
def _motion_range(q0s, q1s, steps, orders, offsets, first, last, joints_int, joints, base, capsules, capsule_link,
                  moving, pairs, cylinders, cylinder_pairs, boxes, human, pad, links, ok, counts) -> None:
    rotations = np.empty((links, 3, 3))
    translations = np.empty((links, 3))
    ends = np.empty((capsules.shape[0], 2, 3))
    dof = q0s.shape[1]
    q = np.empty(dof)
    for m in range(first, last):
        n = steps[m]
        step = 1.0 / n  # as numpy.linspace(0, 1, n + 1) computes its samples
        ok[m] = True
        counts[m] = 0
        for position in range(offsets[m], offsets[m + 1]):
            index = orders[position]
            if index == n:
                for j in range(dof):
                    q[j] = q1s[m, j]
            else:
                t = index * step
                for j in range(dof):
                    q[j] = q0s[m, j] + t * (q1s[m, j] - q0s[m, j])
            counts[m] += 1
            capsule_segments(q, joints_int, joints, base, capsules, capsule_link, rotations, translations, ends)
            if not free_at(ends, capsules, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad):
                ok[m] = False
                break


@njit(cache=True)
def motions_serial(q0s, q1s, steps, orders, offsets, joints_int, joints, base, capsules, capsule_link, moving, pairs,
                   cylinders, cylinder_pairs, boxes, human, pad, links, ok, counts) -> None:
    """Straight motions ``q0s[m] -> q1s[m]`` in ``steps[m]`` steps; the states of motion ``m`` are checked in
    the order ``orders[offsets[m]:offsets[m + 1]]`` (step indices, coarse to fine) up to the first
    collision. ``ok[m]``: all checked states are free; ``counts[m]``: states checked."""
    _motion_range(q0s, q1s, steps, orders, offsets, 0, q0s.shape[0], joints_int, joints, base, capsules, capsule_link,
                  moving, pairs, cylinders, cylinder_pairs, boxes, human, pad, links, ok, counts)


@njit(cache=True, parallel=True)
def motions_parallel(q0s, q1s, steps, orders, offsets, joints_int, joints, base, capsules, capsule_link, moving, pairs,
                     cylinders, cylinder_pairs, boxes, human, pad, links, ok, counts) -> None:
    """:func:`motions_serial` with the motions split over numba's threads (one motion per task)."""
    for m in prange(q0s.shape[0]):
        _motion_range(q0s, q1s, steps, orders, offsets, m, m + 1, joints_int, joints, base, capsules, capsule_link,
                      moving, pairs, cylinders, cylinder_pairs, boxes, human, pad, links, ok, counts)


@njit(cache=True)
def signed_distances(ends, capsules, moving, pairs, cylinders, cylinder_pairs, boxes, human, pad,
                     to_boxes, to_human, self_pairs, to_cylinders) -> None:
    """Every signed distance [m] at ``ends`` (no early exit, no broad phase): capsule-box (C, K),
    capsule-arm (C, H), self pairs (P,), cylinder pairs (Q,); NaN where a pair is not tested.

    Outside a shape the value is exact; where a capsule's segment enters a
    box or cylinder it is minus (radius + depth of the segment's deepest point).
    """
    for c in range(capsules.shape[0]):
        radius = capsules[c, 6] + pad
        for k in range(boxes.shape[0]):
            if not moving[c]:
                to_boxes[c, k] = np.nan
                continue
            sq = _box_sq(ends, c, boxes[k])
            if sq > 0.0:
                to_boxes[c, k] = math.sqrt(sq) - radius
            else:
                box = boxes[k]
                ax, ay, az = ends[c, 0, 0] - box[0], ends[c, 0, 1] - box[1], ends[c, 0, 2] - box[2]
                bx, by, bz = ends[c, 1, 0] - box[0], ends[c, 1, 1] - box[1], ends[c, 1, 2] - box[2]
                to_boxes[c, k] = segment_box_depth(
                    box[3] * ax + box[6] * ay + box[9] * az, box[4] * ax + box[7] * ay + box[10] * az, box[5] * ax + box[8] * ay + box[11] * az,
                    box[3] * bx + box[6] * by + box[9] * bz, box[4] * bx + box[7] * by + box[10] * bz, box[5] * bx + box[8] * by + box[11] * bz,
                    box[12], box[13], box[14],
                ) - radius
        for k in range(human.shape[0]):
            arm = human[k]
            if not moving[c]:
                to_human[c, k] = np.nan
                continue
            sq = segment_segment_sq(ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2], ends[c, 1, 0], ends[c, 1, 1], ends[c, 1, 2],
                                    arm[0], arm[1], arm[2], arm[3], arm[4], arm[5])
            to_human[c, k] = math.sqrt(sq) - capsules[c, 6] - arm[6]
    for p in range(pairs.shape[0]):
        c, d = pairs[p, 0], pairs[p, 1]
        self_pairs[p] = math.sqrt(_segments_sq(ends, c, d)) - capsules[c, 6] - capsules[d, 6]
    for p in range(cylinder_pairs.shape[0]):
        y, c = cylinder_pairs[p, 0], cylinder_pairs[p, 1]
        cylinder = cylinders[y]
        radius = capsules[c, 6] + pad
        sq = segment_cylinder_sq(ends[c, 0], ends[c, 1], cylinder[0:3], cylinder[3:6], cylinder[6], cylinder[7], -1.0)
        if sq > 0.0:
            to_cylinders[p] = math.sqrt(sq) - radius
        else:
            to_cylinders[p] = segment_cylinder_depth(ends[c, 0], ends[c, 1], cylinder[0:3], cylinder[3:6], cylinder[6], cylinder[7]) - radius
