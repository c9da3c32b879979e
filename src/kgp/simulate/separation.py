"""Separation between the robot and the worker's arm: the distance [m] from the robot's capsules to
each of the arm's three capsules, for many states at once (numba).

The reachable set of :mod:`kgp.simulate.prediction` is the arm's capsules grown by a radius per
capsule; a state is outside it when its distance to each capsule exceeds that capsule's growth, so
one distance per (state, arm capsule) answers the check for every time. The episode's separation
(:attr:`kgp.simulate.result.EpisodeResult.min_separation_m`) is the same distance to the true arm.

The robot's capsules come from the fast checker's packed scene
(:meth:`kgp.collision.CollisionChecker.kernel_scene`); like the checker, the root link's shapes (the
base housing) do not count against the arm.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from kgp.errors import InputError
from kgp.geometry.kernels import capsule_segments
from kgp.geometry.primitives import segment_segment_sq


def arm_axes(lengths, joints: np.ndarray) -> np.ndarray:
    """Capsule axes (M, 3, 2, 3) [m] of the arm at joints (M, 4, 3), placed as the checker places them
    (:func:`kgp.backends.fast.arm_segments`: each capsule keeps its own length, centred on its segment)."""
    joints = np.asarray(joints, dtype=float).reshape(-1, 4, 3)
    a, b = joints[:, :-1], joints[:, 1:]
    d = b - a
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    direction = np.where(n > 0, d / np.where(n > 0, n, 1.0), np.array([0.0, 0.0, 1.0]))
    half = (np.asarray(lengths, dtype=float) / 2)[None, :, None]
    centre = (a + b) / 2
    return np.stack([centre - direction * half, centre + direction * half], axis=2)


@njit(cache=True)
def _distances(qs, axes, radii, joints_int, joints, base, capsules, capsule_link, moving, links, out) -> None:
    """out[m, h]: the smallest distance [m] between the robot's moving capsules at ``qs[m]`` and arm capsule
    ``h`` (axis ``axes[m, h]``, radius ``radii[h]``); negative where they overlap."""
    rotations, translations = np.empty((links, 3, 3)), np.empty((links, 3))
    ends = np.empty((capsules.shape[0], 4, 3))
    for m in range(qs.shape[0]):
        capsule_segments(qs, m, joints_int, joints, base, capsules, capsule_link, rotations, translations, ends)
        for h in range(axes.shape[1]):
            best = math.inf
            for c in range(capsules.shape[0]):
                if not moving[c]:
                    continue
                sq = segment_segment_sq(ends[c, 0, 0], ends[c, 0, 1], ends[c, 0, 2], ends[c, 1, 0], ends[c, 1, 1],
                                        ends[c, 1, 2], axes[m, h, 0, 0], axes[m, h, 0, 1], axes[m, h, 0, 2],
                                        axes[m, h, 1, 0], axes[m, h, 1, 1], axes[m, h, 1, 2])
                gap = math.sqrt(sq) - capsules[c, 6]
                if gap < best:
                    best = gap
            out[m, h] = best - radii[h]


class Separation:
    """Distances from the robot to the arm in ``checker``'s workspace (the fast backend's packed scene).

    Args:
        checker: a :class:`kgp.collision.CollisionChecker` with the ``fast`` backend and a worker's arm.
    """

    def __init__(self, checker) -> None:
        scene = checker.kernel_scene()
        if scene is None:
            raise InputError("the bounded prediction and the separation need the fast checker (--backend fast)")
        chain_int, chain, base, capsules, capsule_link, moving = scene[:6]
        self._robot = (chain_int, chain, base, capsules, capsule_link, moving, int(scene[-1]))
        arm = checker.workspace.human
        self.lengths = np.asarray(arm.lengths, dtype=float)
        self.radii = np.asarray(arm.radii, dtype=float)

    def to_axes(self, qs: np.ndarray, axes: np.ndarray) -> np.ndarray:
        """Distance [m] of each state of ``qs`` (M, 6) to each arm capsule, the capsules' axes ``axes``
        (M, 3, 2, 3) or one set for all (3, 2, 3); (M, 3), negative where they overlap."""
        qs = np.ascontiguousarray(np.asarray(qs, dtype=float).reshape(-1, 6))
        axes = np.asarray(axes, dtype=float)
        if axes.ndim == 3:
            axes = np.broadcast_to(axes, (len(qs),) + axes.shape)
        out = np.empty((len(qs), len(self.radii)))
        chain_int, chain, base, capsules, capsule_link, moving, links = self._robot
        _distances(qs, np.ascontiguousarray(axes), self.radii, chain_int, chain, base, capsules, capsule_link,
                   moving, links, out)
        return out

    def to_poses(self, qs: np.ndarray, poses: np.ndarray) -> np.ndarray:
        """:meth:`to_axes` with the arm at joints ``poses`` (M, 4, 3) [m], one per state; (M, 3)."""
        return self.to_axes(qs, arm_axes(self.lengths, poses))


def valid_among(checker, separation: Separation | None, states: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Whether each of ``states`` (M, 6) [rad] is valid with the arm at its own pose, ``poses`` (M, 4, 3) [m];
    (M,) bool: as :meth:`kgp.collision.CollisionChecker.first_invalid_among` decides each state, in one batch.

    With ``separation`` (the fast checker's), the limits, the boxes and the robot's own links are one
    batch check of ``checker`` without the arm, and the arm is a distance > 0 to each of its capsules (the
    checker's own test, ``tests/simulate/test_prediction.py``): two compiled calls, where the checker
    packs the arm's capsules again for every state (about 0.1 ms each). Without it (pybullet), state by state.
    """
    states = np.asarray(states, dtype=float).reshape(-1, 6)
    poses = np.asarray(poses, dtype=float).reshape(len(states), 4, 3)
    if separation is None:
        valid = np.ones(len(states), dtype=bool)
        i = 0
        while i < len(states):
            bad = checker.first_invalid_among(states[i:], poses[i:])
            if bad is None:
                break
            valid[i + bad] = False
            i += bad + 1
        return valid
    valid = checker.with_human(None).is_valid_batch(states)
    inside = np.flatnonzero(valid)
    if len(inside):
        valid[inside] = separation.to_poses(states[inside], poses[inside]).min(axis=1) > 0
    return valid


def first_invalid(valid: np.ndarray) -> int | None:
    """Index of the first False of ``valid`` (M,) bool; None if there is none."""
    bad = np.flatnonzero(~valid)
    return int(bad[0]) if len(bad) else None

