"""A stand-in motion generator for tests (a module, so worker processes can unpickle it)."""

from __future__ import annotations

import numpy as np


class StepToward:
    """A fixed-size joint step toward the target, with the network's ``predict`` interface.

    It exercises the planners' logic (acceptance, interpolation, stitching,
    repair, re-planning) with a predictor whose mistakes are easy to provoke:
    it walks straight into boxes and into the worker's arm.
    """

    def __init__(self, step: float = 0.25) -> None:
        self.step = step
        self.calls = 0

    def predict(self, current, goal, corners):
        self.calls += 1
        current, goal = np.atleast_2d(current), np.atleast_2d(goal)
        delta = goal - current
        norm = np.linalg.norm(delta, axis=1, keepdims=True)
        return current + delta / np.maximum(norm, 1e-12) * np.minimum(norm, self.step)
