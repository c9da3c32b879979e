"""Views that count no references: the same data, shape and strides as their arrays (seeded properties)."""

from __future__ import annotations

import numpy as np
from numba import njit

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.geometry.borrowed import borrowed, borrowed_scene
from kgp.world.workspace import load_workspace


@njit
def _read_and_write(array, value):
    view = borrowed(array)
    total = 0.0
    for x in view.ravel():
        total += x
    view.ravel()[0] = value
    return total, view.shape, view.strides


@njit
def _passed_through(number):
    return borrowed(number) + 1


def test_a_view_reads_and_writes_its_array():
    """Property (seeded): a view sums to its array's sum, has its shape and strides, and a write through it lands in it."""
    rng = np.random.default_rng(7)
    for shape in ((5,), (3, 4), (2, 3, 4), (8, 17)):
        array = rng.standard_normal(shape)
        expected = float(array.sum())
        total, view_shape, strides = _read_and_write(array, 42.0)
        assert np.isclose(total, expected)
        assert view_shape == array.shape and strides == array.strides
        assert array.ravel()[0] == 42.0


def test_other_values_pass_through():
    assert _passed_through(2) == 3
    assert _passed_through(0.5) == 1.5


def test_a_scene_keeps_every_array_and_its_two_numbers():
    """The packed scene's tuple comes back element for element (arrays equal, ``pad`` and ``links`` as they were)."""
    checker = CollisionChecker(load_workspace(SHIPPED / "train/ws04.yaml"))
    try:
        scene = checker.kernel_scene()
        back = _scene_back(scene)
        for a, b in zip(scene, back):
            if isinstance(a, np.ndarray):
                np.testing.assert_array_equal(a, b)
            else:
                assert a == b
    finally:
        checker.close()


@njit
def _scene_back(scene):
    """Copies of the views' arrays (a view itself must not leave the compiled code: it would not keep its array alive)."""
    view = borrowed_scene(scene)
    return (view[0].copy(), view[1].copy(), view[2].copy(), view[3].copy(), view[4].copy(), view[5].copy(),
            view[6].copy(), view[7].copy(), view[8].copy(), view[9].copy(), view[10].copy(), view[11], view[12])

