"""The distances behind rrtconnect-fast's proved stretches: what they call free is free (seeded properties, real scenes)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.geometry.kernels import BALL, capsule_segments, round_sq, signed_distances
from kgp.planner import rrtconnect_bounds as bounds
from kgp.planner import rrtconnect_kernel as kernel
from kgp.planner.rrtconnect_clearance import SLACK, _cylinder_steps, _fewer, clear_steps
from kgp.planner.rrtconnect_rates import motion_rates
from kgp.world.workspace import load_workspace


@pytest.fixture(scope="module", params=["train/ws04.yaml", "dynamic/ws01-worker.yaml"])
def checker(request):
    checker = CollisionChecker(load_workspace(SHIPPED / request.param))
    yield checker
    checker.close()


def _distances(checker, qs):
    """Every self pair's and every round-shape pair's signed distance [m] at each of ``qs`` (N, dof): (N, P + Q)."""
    scene = checker.kernel_scene()
    capsules, count, pairs = scene[3], len(scene[3]), len(scene[6])
    work = (np.empty((scene[12], 3, 3)), np.empty((scene[12], 3)), np.empty((count, 4, 3)))
    out = np.empty((len(qs), pairs + len(scene[8])))
    for i in range(len(qs)):
        capsule_segments(qs, i, scene[0], scene[1], scene[2], capsules, scene[4], *work)
        signed_distances(work[2], capsules, scene[5], scene[6], scene[7], scene[8], scene[9], scene[10], scene[11],
                         np.empty((count, len(scene[9]))), np.empty((count, len(scene[10]))), out[i, :pairs],
                         out[i, pairs:])
    return out


def test_pairs_left_out_of_the_proofs_stay_apart_and_depend_on_one_joint(checker):
    """Property (seeded): a self or round-shape pair the scan left out of the proofs (NEVER) keeps its distance above 0 on
    random states, and that distance does not change when every joint but its main one moves."""
    scene = checker.kernel_scene()
    _, relative = bounds.levers(checker, scene)
    table = bounds.segment_levers(scene, checker.robot.dof)
    pairs = scene[6]
    moves = checker.kernel_levers() > 0
    turning = table[scene[8][:, 1]].copy()
    turning[bounds._axial_shapes(scene)[scene[8][:, 0]], 0] = 0.0  # the base housing ignores the first joint
    raw = np.vstack([np.where(moves[pairs[:, 0]] & ~moves[pairs[:, 1]], table[pairs[:, 0]], 0.0) + np.where(
        moves[pairs[:, 1]] & ~moves[pairs[:, 0]], table[pairs[:, 1]], 0.0), turning])
    left_out = np.flatnonzero((relative == bounds.NEVER).all(axis=1))
    assert np.any(left_out < len(pairs)) and np.any(left_out >= len(pairs))  # the UR5e's wrist, the base housing
    rng = np.random.default_rng(31)
    qs = checker.robot.sample(rng, 2000)
    distances = _distances(checker, qs)
    assert np.all(distances[:, left_out] > 0)
    for p in left_out:
        joint = int(np.argmax(raw[p]))
        others = checker.robot.sample(rng, len(qs))
        others[:, joint] = qs[:, joint]
        np.testing.assert_allclose(_distances(checker, others)[:, p], distances[:, p], atol=1e-6)


def test_states_within_the_clear_steps_are_free(checker):
    """Property (seeded): around a free state on a random motion, every state within the steps ``clear_steps``
    returns is free by the checker; -1 only where the state is within the slack of a contact or in one."""
    scene = checker.kernel_scene()
    levers, relative = bounds.levers(checker, scene)
    lower, upper = np.asarray(checker.robot.lower), np.asarray(checker.robot.upper)
    q, work, _, grown, spread = kernel.scratch(lower, upper, checker.resolution, relative, scene)
    rng = np.random.default_rng(5)
    starts = checker.robot.sample(rng, 300)
    ends_of = checker.robot.sample(rng, 300)
    proved = 0
    for a, b in zip(starts, ends_of):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / checker.resolution - 1e-9)))
        motion_rates(a, b, 1.0 / n, levers, relative, scene, grown, spread)
        mid = int(rng.integers(1, n + 1))
        q[0] = a + mid / n * (b - a)
        capsule_segments(q, 0, scene[0], scene[1], scene[2], scene[3], scene[4], *work)
        k = clear_steps(work, n, scene, levers, relative, grown, spread)
        if k < 0:
            continue
        assert checker.is_valid(q[0])
        around = np.arange(max(0, mid - k), min(n, mid + k) + 1)
        states = a + (around / n)[:, None] * (b - a)
        assert checker.is_valid_batch(states).all()
        proved += k
    assert proved > 0


def test_cylinder_steps_are_the_exact_distances_steps(checker):
    """Property (seeded): the cylinder pairs' steps from the stopped bisection (``_cylinder_steps``) are the steps the
    exact distance gives (``_fewer`` of :func:`kgp.geometry.kernels.round_sq`'s minimum), -1 included, over random
    states, closing rates and caps, the rates spread so that every outcome (the cap, fewer steps, -1) occurs."""
    scene = checker.kernel_scene()
    cylinders, cylinder_pairs, capsules = scene[7], scene[8], scene[3]
    work = (np.empty((scene[12], 3, 3)), np.empty((scene[12], 3)), np.empty((len(capsules), 4, 3)))
    rng = np.random.default_rng(11)
    outcomes = set()
    solid = [p for p in range(len(cylinder_pairs)) if cylinders[cylinder_pairs[p, 0], 15] != BALL]
    assert solid
    for q in checker.robot.sample(rng, 400):
        capsule_segments(q[None, :], 0, scene[0], scene[1], scene[2], capsules, scene[4], *work)
        for p in solid:
            y, c = cylinder_pairs[p]
            base = capsules[c, 6] + scene[11] + SLACK
            rate, best = 10.0 ** rng.uniform(-5, -1), int(rng.integers(0, 300))
            exact = round_sq(work[2], c, cylinders, y, -1.0)
            reach = base + best * rate
            expected = best if exact > reach * reach else _fewer(exact, base, rate, best)
            assert _cylinder_steps(work[2], c, cylinders, y, base, rate, best) == expected
            outcomes.add(np.sign(expected - best) if expected >= 0 else -2)
    assert {0, -1} <= outcomes  # the cap, and fewer steps than the cap
