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


def test_segment_cylinder_distance():
    rng = np.random.default_rng(3)
    for _ in range(300):
        center = rng.uniform(-0.2, 0.2, 3)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        half, radius = rng.uniform(0.02, 0.2), rng.uniform(0.02, 0.2)
        a, b = rng.uniform(-0.6, 0.6, (2, 3))
        exact = segment_cylinder_sq(a, b, center, axis, half, radius, -1.0)
        dense = _cylinder_sq_dense(a, b, center, axis, half, radius)
        assert exact <= dense + 1e-12
        assert math.sqrt(dense) - math.sqrt(exact) <= np.linalg.norm(b - a) / (len(SAMPLES) - 1) + 1e-9
