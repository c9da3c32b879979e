"""kgp.files.numbers.as_number: what every file reader accepts as a number."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kgp.files.numbers import as_number


@pytest.mark.parametrize(("value", "expected"), [
    (3, 3.0), (-2.5, -2.5), (np.float32(0.5), 0.5), (np.int64(7), 7.0), (10 ** 400, math.inf), (-(10 ** 400), -math.inf),
])
def test_numbers_read_as_floats(value, expected):
    assert as_number(value) == expected and isinstance(as_number(value), float)


@pytest.mark.parametrize("value", [True, False, "1.0", None, [1.0], {"a": 1}, b"1"])
def test_anything_else_is_not_a_number(value):
    assert as_number(value) is None


def test_nan_and_infinity_are_left_to_the_caller():
    assert math.isnan(as_number(float("nan"))) and as_number(float("inf")) == math.inf
