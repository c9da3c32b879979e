"""Exact squared distances between a segment and a box, a segment, a solid cylinder, a point (numba scalars).

A capsule is a segment and a radius, so capsule-vs-X distances are these
segment distances less the radius. Every function takes plain float64 values
and small arrays and allocates nothing, so the batched kernels
(:mod:`kgp.geometry.kernels`) can call them millions of times a second.

Segment vs axis-aligned box. In the box frame the point ``a + t d`` of the
segment (t in [0, 1]) has squared distance ``D(t) = sum_i max(0, |a_i + t d_i| - h_i)^2``
to the box of half extents ``h``: a convex, continuously differentiable,
piecewise-quadratic function whose pieces end where the segment crosses one
of the six face planes. Its derivative is continuous, piecewise linear and
non-decreasing, so the minimum is found exactly by walking the sorted
breakpoints to the piece where the derivative changes sign and solving the
linear equation there. A segment that enters the box has ``D = 0``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# sin and cos of one angle at once (:func:`sin_cos`): pi/2 in three parts of 33, 33 and 53 bits (Cody and
# Waite's reduction: k * part is exact for |k| < 2^20), and the Taylor coefficients of sin (x^3 .. x^17) and
# cos (x^4 .. x^18), whose first omitted terms are below 1e-19 on [-pi/4, pi/4].
_PI_2_PARTS = (1.5707963267341256, 6.077100506303966e-11, 2.0222662487959506e-21)
_TWO_OVER_PI = 0.6366197723675814
_S3, _S5, _S7, _S9, _S11, _S13, _S15, _S17 = (-1.0 / 6, 1.0 / 120, -1.0 / 5040, 1.0 / 362880, -1.0 / 39916800,
                                              1.0 / 6227020800, -1.0 / 1307674368000, 1.0 / 355687428096000)
_C4, _C6, _C8, _C10, _C12, _C14, _C16, _C18 = (1.0 / 24, -1.0 / 720, 1.0 / 40320, -1.0 / 3628800, 1.0 / 479001600,
                                               -1.0 / 87178291200, 1.0 / 20922789888000, -1.0 / 6402373705728000)


@njit(cache=True, inline="always")
def sin_cos(x: float) -> tuple[float, float]:
    """(sin x, cos x) within 1.5 ulp of the exact values (libm: 0.5 ulp), without libm's two calls and its
    branches: one range reduction to [-pi/4, pi/4], two polynomials, the quadrant chosen by selects. It is
    what a joint turn costs in forward kinematics (6 of them per configuration: 125 ns with libm, 70 ns
    with this on this machine). Beyond |x| >= 1e5 (never a joint angle) and for NaN: libm."""
    if not abs(x) < 1e5:
        return math.sin(x), math.cos(x)
    k = math.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - k * _PI_2_PARTS[0]) - k * _PI_2_PARTS[1]) - k * _PI_2_PARTS[2]
    z = r * r
    s = r + r * z * (_S3 + z * (_S5 + z * (_S7 + z * (_S9 + z * (_S11 + z * (_S13 + z * (_S15 + z * _S17)))))))
    c = 1.0 - 0.5 * z + z * z * (_C4 + z * (_C6 + z * (_C8 + z * (_C10 + z * (_C12 + z * (_C14 + z * (_C16 + z * _C18)))))))
    quadrant = int(k)
    swap = (quadrant & 1) == 1
    sin_x = c if swap else s
    cos_x = s if swap else c
    if quadrant & 2:
        sin_x = -sin_x
    if (quadrant + 1) & 2:
        cos_x = -cos_x
    return sin_x, cos_x


@njit(cache=True, inline="always")
def _excess(x: float, h: float) -> float:
    """Signed amount by which coordinate ``x`` lies outside the slab [-h, h] (0 inside)."""
    if x > h:
        return x - h
    if x < -h:
        return x + h
    return 0.0


@njit(cache=True)
def _box_sq_at(a0, a1, a2, d0, d1, d2, h0, h1, h2, t) -> float:
    e0 = _excess(a0 + t * d0, h0)
    e1 = _excess(a1 + t * d1, h1)
    e2 = _excess(a2 + t * d2, h2)
    return e0 * e0 + e1 * e1 + e2 * e2


@njit(cache=True)
def _box_slope_at(a0, a1, a2, d0, d1, d2, h0, h1, h2, t) -> float:
    """Half the derivative of the squared distance at ``t``."""
    return (_excess(a0 + t * d0, h0) * d0 + _excess(a1 + t * d1, h1) * d1 + _excess(a2 + t * d2, h2) * d2)


@njit(cache=True)
def segment_box_sq(a0, a1, a2, b0, b1, b2, h0, h1, h2) -> float:
    """Squared distance [m^2] from the segment ``a``-``b`` (box frame [m]) to the box [-h, h]^3."""
    d0, d1, d2 = b0 - a0, b1 - a1, b2 - a2
    g = _box_slope_at(a0, a1, a2, d0, d1, d2, h0, h1, h2, 0.0)
    if g >= 0.0:
        return _box_sq_at(a0, a1, a2, d0, d1, d2, h0, h1, h2, 0.0)
    g1 = _box_slope_at(a0, a1, a2, d0, d1, d2, h0, h1, h2, 1.0)
    if g1 <= 0.0:
        return _box_sq_at(a0, a1, a2, d0, d1, d2, h0, h1, h2, 1.0)
    # The slope is non-decreasing: the root lies between the last breakpoint where it is < 0 and the
    # first where it is >= 0, and no breakpoint lies between those two, so the slope is linear there.
    lo, g_lo, hi, g_hi = 0.0, g, 1.0, g1
    for axis in range(3):
        a = a0 if axis == 0 else (a1 if axis == 1 else a2)
        d = d0 if axis == 0 else (d1 if axis == 1 else d2)
        h = h0 if axis == 0 else (h1 if axis == 1 else h2)
        if d != 0.0:
            for face in (-h, h):
                t = (face - a) / d
                if lo < t < hi:
                    slope = _box_slope_at(a0, a1, a2, d0, d1, d2, h0, h1, h2, t)
                    if slope < 0.0:
                        lo, g_lo = t, slope
                    else:
                        hi, g_hi = t, slope
    t = lo + (hi - lo) * (-g_lo) / (g_hi - g_lo)
    return min(_box_sq_at(a0, a1, a2, d0, d1, d2, h0, h1, h2, t), _box_sq_at(a0, a1, a2, d0, d1, d2, h0, h1, h2, hi))


@njit(cache=True)
def _max_linear(slopes, offsets, t) -> float:
    value = -math.inf
    for k in range(len(slopes)):
        value = max(value, offsets[k] + slopes[k] * t)
    return value


@njit(cache=True)
def segment_box_depth(a0, a1, a2, b0, b1, b2, h0, h1, h2) -> float:
    """``min_t max_i (|x_i(t)| - h_i)`` [m]: how deep the segment's deepest point lies in the box (< 0 inside).

    The maximum of six linear functions of ``t`` is convex and piecewise
    linear, so its minimum lies at an end or where two of them cross.
    """
    a = (a0, a1, a2)
    d = (b0 - a0, b1 - a1, b2 - a2)
    h = (h0, h1, h2)
    slopes = np.empty(6)
    offsets = np.empty(6)
    for i in range(3):
        slopes[2 * i], offsets[2 * i] = d[i], a[i] - h[i]
        slopes[2 * i + 1], offsets[2 * i + 1] = -d[i], -a[i] - h[i]
    best = min(_max_linear(slopes, offsets, 0.0), _max_linear(slopes, offsets, 1.0))
    for i in range(6):
        for j in range(i + 1, 6):
            if slopes[i] != slopes[j]:
                t = (offsets[j] - offsets[i]) / (slopes[i] - slopes[j])
                if 0.0 <= t <= 1.0:
                    best = min(best, _max_linear(slopes, offsets, t))
    return best


@njit(cache=True)
def segment_segment_sq(p0, p1, p2, q0, q1, q2, r0, r1, r2, s0, s1, s2) -> float:
    """Squared distance [m^2] between the segments ``p``-``q`` and ``r``-``s`` (Ericson, *Real-Time
    Collision Detection*, 5.1.9: closest points of two segments, degenerate ones included)."""
    d1x, d1y, d1z = q0 - p0, q1 - p1, q2 - p2
    d2x, d2y, d2z = s0 - r0, s1 - r1, s2 - r2
    rx, ry, rz = p0 - r0, p1 - r1, p2 - r2
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    eps = 1e-18
    if a <= eps and e <= eps:
        return rx * rx + ry * ry + rz * rz
    if a <= eps:
        s = 0.0
        t = min(max(f / e, 0.0), 1.0)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e <= eps:
            t = 0.0
            s = min(max(-c / a, 0.0), 1.0)
        else:
            b = d1x * d2x + d1y * d2y + d1z * d2z
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > 0.0 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t = 0.0
                s = min(max(-c / a, 0.0), 1.0)
            elif t > 1.0:
                t = 1.0
                s = min(max((b - c) / a, 0.0), 1.0)
    x = rx + d1x * s - d2x * t
    y = ry + d1y * s - d2y * t
    z = rz + d1z * s - d2z * t
    return x * x + y * y + z * z


@njit(cache=True)
def segment_point_sq(a, b, point) -> float:
    """Squared distance [m^2] from the segment ``a``-``b`` (3,) to ``point`` (3,): the closest point's
    parameter is the projection clamped to [0, 1] (closed form; a ball's distance is its root less the radius)."""
    dx, dy, dz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    ux, uy, uz = point[0] - a[0], point[1] - a[1], point[2] - a[2]
    length_sq = dx * dx + dy * dy + dz * dz
    t = 0.0
    if length_sq > 0.0:
        t = min(max((ux * dx + uy * dy + uz * dz) / length_sq, 0.0), 1.0)
    x, y, z = ux - t * dx, uy - t * dy, uz - t * dz
    return x * x + y * y + z * z


@njit(cache=True)
def _cylinder_terms(h0, hd, w0, wd, half, radius, t):
    """(squared distance, half its derivative) at ``t`` of the point (axial h, radial w) to the solid cylinder."""
    h = h0 + t * hd
    wx, wy, wz = w0[0] + t * wd[0], w0[1] + t * wd[1], w0[2] + t * wd[2]
    rho = math.sqrt(wx * wx + wy * wy + wz * wz)
    ez = abs(h) - half
    er = rho - radius
    value, slope = 0.0, 0.0
    if ez > 0.0:
        value += ez * ez
        slope += ez * (hd if h > 0 else -hd)
    if er > 0.0:
        value += er * er
        slope += er * (wx * wd[0] + wy * wd[1] + wz * wd[2]) / rho
    return value, slope


@njit(cache=True)
def segment_cylinder_sq(a, b, center, axis, half, radius, enough, apart=math.inf) -> float:
    """Squared distance [m^2] from the segment ``a``-``b`` (3,) to a solid cylinder (centre, unit axis, half length, radius).

    The squared distance to a convex set is convex and continuously
    differentiable along the segment, so bisection on the sign of its
    derivative finds the minimum (to 2^-60 of the segment). Two early answers,
    both exact decisions: a value <= ``enough`` seen (a collision is certain;
    pass -1 for the exact minimum) returns it; a proved lower bound > ``apart``
    (the two apart by more than the caller asks; inf for the exact minimum)
    returns that bound. The bound is where the tangents at the bracket's ends
    cross (a convex function lies above its tangents): it closes in on the
    minimum as the bracket shrinks, so a segment well clear stops in a few
    steps instead of sixty.
    """
    ux, uy, uz = a[0] - center[0], a[1] - center[1], a[2] - center[2]
    dx, dy, dz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    h0 = ux * axis[0] + uy * axis[1] + uz * axis[2]
    hd = dx * axis[0] + dy * axis[1] + dz * axis[2]
    if apart < math.inf:
        # the whole segment beyond one end face by more than sqrt(apart): no point of it is closer
        beyond = min(h0, h0 + hd) - half if h0 > 0.0 else -max(h0, h0 + hd) - half
        if beyond > 0.0 and beyond * beyond > apart:
            return beyond * beyond
    w0 = (ux - h0 * axis[0], uy - h0 * axis[1], uz - h0 * axis[2])
    wd = (dx - hd * axis[0], dy - hd * axis[1], dz - hd * axis[2])
    v0, g0 = _cylinder_terms(h0, hd, w0, wd, half, radius, 0.0)
    if g0 >= 0.0 or v0 <= enough:
        return v0
    v1, g1 = _cylinder_terms(h0, hd, w0, wd, half, radius, 1.0)
    if g1 <= 0.0 or v1 <= enough:
        return v1
    lo, hi = 0.0, 1.0
    v_lo, g_lo, v_hi, g_hi = v0, g0, v1, g1
    best = min(v0, v1)
    for _ in range(60):
        if apart < math.inf:
            # tangents v_lo + 2 g_lo (t - lo) and v_hi + 2 g_hi (t - hi) (g: half the slope) cross at t*;
            # g_lo < 0 < g_hi, so the lower of the two lines' maximum over [lo, hi] is their value there
            cross = (v_hi - v_lo + 2.0 * (g_lo * lo - g_hi * hi)) / (2.0 * (g_lo - g_hi))
            bound = v_lo + 2.0 * g_lo * (cross - lo)
            if bound > apart:
                return bound
        mid = 0.5 * (lo + hi)
        value, slope = _cylinder_terms(h0, hd, w0, wd, half, radius, mid)
        best = min(best, value)
        if best <= enough:
            return best
        if slope > 0.0:
            hi, v_hi, g_hi = mid, value, slope
        elif slope < 0.0:
            lo, v_lo, g_lo = mid, value, slope
        else:
            return best
    return best


@njit(cache=True)
def _cylinder_depth_at(a, b, center, axis, half, radius, t) -> float:
    x = a[0] + t * (b[0] - a[0]) - center[0]
    y = a[1] + t * (b[1] - a[1]) - center[1]
    z = a[2] + t * (b[2] - a[2]) - center[2]
    h = x * axis[0] + y * axis[1] + z * axis[2]
    wx, wy, wz = x - h * axis[0], y - h * axis[1], z - h * axis[2]
    return max(abs(h) - half, math.sqrt(wx * wx + wy * wy + wz * wz) - radius)


@njit(cache=True)
def segment_cylinder_depth(a, b, center, axis, half, radius) -> float:
    """``min_t max(|h(t)| - half, rho(t) - radius)`` [m] (< 0: a point of the segment inside), by golden-section search."""
    lo, hi = 0.0, 1.0
    ratio = 0.6180339887498949
    for _ in range(90):
        m1 = hi - ratio * (hi - lo)
        m2 = lo + ratio * (hi - lo)
        if _cylinder_depth_at(a, b, center, axis, half, radius, m1) <= _cylinder_depth_at(a, b, center, axis, half, radius, m2):
            hi = m2
        else:
            lo = m1
    return min(
        _cylinder_depth_at(a, b, center, axis, half, radius, 0.0),
        _cylinder_depth_at(a, b, center, axis, half, radius, 1.0),
        _cylinder_depth_at(a, b, center, axis, half, radius, 0.5 * (lo + hi)),
    )
