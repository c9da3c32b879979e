"""The exact segment distances against dense sampling of the segment (seeded random cases)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kgp.geometry.primitives import segment_box_depth, segment_box_sq, segment_cylinder_sq, segment_segment_sq

SAMPLES = np.linspace(0.0, 1.0, 20001)


def _points(a, b):
    return a + SAMPLES[:, None] * (b - a)


def _box_sq_dense(a, b, half):
    excess = np.maximum(np.abs(_points(a, b)) - half, 0.0)
    return float(np.min(np.sum(excess**2, axis=1)))


def _cylinder_sq_dense(a, b, center, axis, half, radius):
    p = _points(a, b) - center
    h = p @ axis
    rho = np.linalg.norm(p - h[:, None] * axis, axis=1)
    return float(np.min(np.maximum(np.abs(h) - half, 0) ** 2 + np.maximum(rho - radius, 0) ** 2))


@pytest.mark.parametrize("seed", range(5))
def test_segment_box_distance_is_the_minimum_over_the_segment(seed):
    rng = np.random.default_rng(seed)
    for _ in range(200):
        half = rng.uniform(0.01, 0.5, 3)
        a, b = rng.uniform(-0.8, 0.8, (2, 3))
        exact = segment_box_sq(*a, *b, *half)
        dense = _box_sq_dense(a, b, half)
        # exact is a true minimum: never above the sampled one, and below it only by the sampling step
        assert exact <= dense + 1e-15
        step = np.linalg.norm(b - a) / (len(SAMPLES) - 1)
        assert math.sqrt(dense) - math.sqrt(exact) <= step + 1e-12


def test_segment_box_special_cases():
    half = (0.1, 0.2, 0.3)
    assert segment_box_sq(-1.0, 0.0, 0.0, 1.0, 0.0, 0.0, *half) == 0.0  # straight through
    assert segment_box_sq(0.0, 0.0, 0.0, 0.01, 0.0, 0.0, *half) == 0.0  # inside
    assert segment_box_sq(0.2, 0.5, 0.0, 0.2, 0.5, 0.0, *half) == pytest.approx(0.1**2 + 0.3**2)  # a point
    # parallel to a face, 1 mm above it
    assert math.sqrt(segment_box_sq(-1.0, 0.0, 0.301, 1.0, 0.0, 0.301, *half)) == pytest.approx(0.001, abs=1e-15)
    # past a vertex, along the diagonal direction's normal plane
    assert math.sqrt(segment_box_sq(0.2, 0.3, 0.4, 0.2, 0.3, 0.4, *half)) == pytest.approx(math.sqrt(3) * 0.1)


def test_segment_box_depth_is_the_deepest_point():
    rng = np.random.default_rng(7)
    for _ in range(200):
        half = rng.uniform(0.05, 0.5, 3)
        a, b = rng.uniform(-0.6, 0.6, (2, 3))
        dense = float(np.min(np.max(np.abs(_points(a, b)) - half, axis=1)))
        exact = segment_box_depth(*a, *b, *half)
        assert exact <= dense + 1e-12 and dense - exact <= np.linalg.norm(b - a) / (len(SAMPLES) - 1) + 1e-12


@pytest.mark.parametrize("seed", range(3))
def test_segment_segment_distance(seed):
    rng = np.random.default_rng(seed)
    fine = np.linspace(0.0, 1.0, 801)
    for _ in range(100):
        p, q, r, s = rng.uniform(-1, 1, (4, 3))
        if rng.random() < 0.2:
            s = r + rng.uniform(0.5, 2) * (q - p)  # parallel segments
        if rng.random() < 0.1:
            q = p.copy()  # a point
        exact = segment_segment_sq(*p, *q, *r, *s)
        a = p + fine[:, None] * (q - p)
        b = r + fine[:, None] * (s - r)
        dense = float(np.min(np.sum((a[:, None] - b[None]) ** 2, axis=-1)))
        assert exact <= dense + 1e-12
        assert math.sqrt(dense) - math.sqrt(exact) <= (np.linalg.norm(q - p) + np.linalg.norm(s - r)) / 800 + 1e-9


def _random_cylinder_case(rng, spread: float, reach: float):
    """A segment (ends within ``reach`` [m] of the origin) and a solid cylinder (centre within ``spread``):
    (a, b, centre, unit axis, half length, radius)."""
    center = rng.uniform(-spread, spread, 3)
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    half, radius = rng.uniform(0.02, 0.2), rng.uniform(0.02, 0.2)
    a, b = rng.uniform(-reach, reach, (2, 3))
    return a, b, center, axis, half, radius


def test_segment_cylinder_distance():
    rng = np.random.default_rng(3)
    for _ in range(300):
        a, b, center, axis, half, radius = _random_cylinder_case(rng, 0.2, 0.6)
        exact = segment_cylinder_sq(a, b, center, axis, half, radius, -1.0)
        dense = _cylinder_sq_dense(a, b, center, axis, half, radius)
        assert exact <= dense + 1e-12
        assert math.sqrt(dense) - math.sqrt(exact) <= np.linalg.norm(b - a) / (len(SAMPLES) - 1) + 1e-9


def test_segment_cylinder_early_answers_decide_as_the_exact_minimum():
    """With ``enough`` and ``apart`` both the squared radius of a capsule (as the collision kernel asks),
    the answer is <= r^2 exactly when the exact minimum is; an early 'apart' is a true lower bound."""
    rng = np.random.default_rng(11)
    decided = {True: 0, False: 0}
    for _ in range(4000):
        a, b, center, axis, half, radius = _random_cylinder_case(rng, 0.1, 0.5)
        r = rng.uniform(0.01, 0.1)
        exact = segment_cylinder_sq(a, b, center, axis, half, radius, -1.0)
        early = segment_cylinder_sq(a, b, center, axis, half, radius, r * r, r * r)
        assert (early <= r * r) == (exact <= r * r)
        if early > r * r:
            assert early <= exact * (1 + 1e-12) + 1e-300
        decided[bool(exact <= r * r)] += 1
    assert min(decided.values()) > 500  # both answers, many times


def test_sin_cos_within_two_ulp_of_libm():
    from kgp.geometry.primitives import sin_cos

    rng = np.random.default_rng(5)
    xs = np.concatenate([rng.uniform(-7.0, 7.0, 20000), rng.uniform(-1e-6, 1e-6, 1000), np.arange(-16, 17) * np.pi / 8,
                         rng.uniform(-9e4, 9e4, 2000), [0.0, 1e-300, 2e5, -3e7]])
    for x in xs:
        s, c = sin_cos(float(x))
        assert abs(s - math.sin(x)) <= 2 * np.spacing(abs(math.sin(x))) + 1e-300
        assert abs(c - math.cos(x)) <= 2 * np.spacing(abs(math.cos(x))) + 1e-300
    assert all(math.isnan(v) for v in sin_cos(float("nan")))
