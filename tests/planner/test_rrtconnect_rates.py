"""The state's rates behind rrtconnect-fast's proofs: what they say a motion can move, it moves no more (seeded properties)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import REPO, SHIPPED
from kgp.collision import CollisionChecker
from kgp.geometry.kernels import capsule_segments, signed_distances
from kgp.planner import rrtconnect_bounds as bounds
from kgp.planner import rrtconnect_kernel as kernel
from kgp.planner.rrtconnect_rates import motion_rates, pair_speed, state_speeds
from kgp.world.workspace import Box, Workspace, load_workspace


def _cell(robot: str) -> Workspace:
    """Another robot's cell (the UR5, or a six-joint arm given by URDF) with three boxes."""
    return Workspace("other-robot", robot=robot, obstacles=(
        Box("table", (0.0, 0.0, -0.05), (1.6, 1.6, 0.1)),
        Box("pillar", (0.45, 0.0, 0.35), (0.12, 0.12, 0.7)),
        Box("shelf", (-0.3, 0.45, 0.4), (0.4, 0.2, 0.05), (0.0, 0.0, 0.5)),
    ))


@pytest.fixture(scope="module", params=["train/ws04.yaml", "dynamic/ws01-worker.yaml", "ur5", "arm6"])
def checker(request):
    if request.param.endswith(".yaml"):
        workspace = load_workspace(SHIPPED / request.param)
    else:
        workspace = _cell(request.param if request.param == "ur5" else str(REPO / "tests" / "assets" / "arm6.urdf"))
    checker = CollisionChecker(workspace)
    yield checker
    checker.close()


def _segments(checker, qs):
    """The capsules' world segment ends at each of ``qs`` (N, dof): (N, C, 2, 3), and every self and round-shape pair's
    signed distance (N, P + Q)."""
    scene = checker.kernel_scene()
    capsules, pairs = scene[3], len(scene[6])
    work = (np.empty((scene[12], 3, 3)), np.empty((scene[12], 3)), np.empty((len(capsules), 4, 3)))
    ends, distances = np.empty((len(qs), len(capsules), 2, 3)), np.empty((len(qs), pairs + len(scene[8])))
    for i in range(len(qs)):
        capsule_segments(qs, i, scene[0], scene[1], scene[2], capsules, scene[4], *work)
        ends[i] = work[2][:, :2]
        signed_distances(work[2], capsules, scene[5], scene[6], scene[7], scene[8], scene[9], scene[10], scene[11],
                         np.empty((len(capsules), len(scene[9]))), np.empty((len(capsules), len(scene[10]))),
                         distances[i, :pairs], distances[i, pairs:])
    return ends, distances


def _motions(checker, rng, count):
    """Seeded motions (a, b, n) of OMPL's range or shorter, and a state index ``mid`` on each."""
    lower, upper = np.asarray(checker.robot.lower), np.asarray(checker.robot.upper)
    for _ in range(count):
        a = checker.robot.sample(rng, 1)[0]
        b = np.clip(a + rng.normal(0.0, rng.uniform(0.05, 1.2), 6), lower, upper)
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / checker.resolution - 1e-9)))
        yield a, b, n, int(rng.integers(0, n + 1))


def test_points_move_no_farther_than_the_state_rates_say(checker):
    """Property (seeded): within k steps either way of a state on a random motion, every capsule's segment ends move at
    most min(chain rate k, A k + B k^2), and every self and round-shape pair's distance changes by at most its rate
    over k steps times k; a state's r_j never exceeds the chain's lever."""
    scene = checker.kernel_scene()
    levers, relative = bounds.levers(checker, scene)
    lower, upper = np.asarray(checker.robot.lower), np.asarray(checker.robot.upper)
    q, work, _, grown, spread = kernel.scratch(lower, upper, checker.resolution, relative, scene)
    dof, count = len(lower), len(scene[6])
    rng = np.random.default_rng(23)
    tightened = 0
    for a, b, n, mid in _motions(checker, rng, 150):
        motion_rates(a, b, 1.0 / n, levers, relative, scene, grown, spread)
        q[0] = a + mid / n * (b - a)
        capsule_segments(q, 0, scene[0], scene[1], scene[2], scene[3], scene[4], *work)
        state_speeds(work[0], work[1], work[2], scene[0], scene[1], scene[4], levers, grown, spread)
        assert np.all(grown[:, 11:11 + dof] <= levers + 1e-12)
        steps = np.unique(np.clip(rng.integers(1, 40, 6), 1, n))
        around = np.concatenate([mid - steps, mid + steps])
        keep = (around >= 0) & (around <= n)
        k_of = np.abs(np.concatenate([steps, steps]))[keep]
        states = a + (around[keep] / n)[:, None] * (b - a)
        ends, distances = _segments(checker, np.vstack([q[0][None], states]))
        moved = np.max(np.linalg.norm(ends[1:] - ends[0], axis=-1), axis=-1)  # (S, C)
        bound = np.minimum(grown[:, 9][None] * k_of[:, None],
                           grown[:, 8][None] * k_of[:, None] + grown[:, 10][None] * k_of[:, None] ** 2)
        assert np.all(moved <= bound + 1e-12)
        tightened += int(np.sum(grown[:, 8] < grown[:, 9] - 1e-9))
        for p in range(len(relative)):
            if spread[1, p] <= 0.0:
                continue
            first, second = (scene[6][p, 0], scene[6][p, 1]) if p < count else (scene[8][p - count, 1], -1)
            for k, distance in zip(k_of, distances[1:, p]):
                rate = min(spread[1, p], pair_speed(p, first, second, int(k), relative, levers, grown, spread))
                assert abs(distance - distances[0, p]) <= rate * k + 1e-12
    assert tightened > 0  # the state's distances lower some rate below the chain's


def test_swept_motions_answer_as_the_checker(checker):
    """Property (seeded): with the state's rates, every motion's answer is the checker's (random motions, long and short)."""
    scene = checker.kernel_scene()
    levers, relative = bounds.levers(checker, scene)
    lower, upper = np.asarray(checker.robot.lower, dtype=float), np.asarray(checker.robot.upper, dtype=float)
    q, work, fifo, grown, spread = kernel.scratch(lower, upper, checker.resolution, relative, scene)
    rng = np.random.default_rng(2)
    answers = set()
    for _ in range(300):
        a, b = checker.robot.sample(rng, 2)
        b = a + (b - a) * rng.uniform(0.05, 0.6)
        valid = checker.is_motion_valid(a, b)
        assert (kernel.swept(a, b, checker.resolution, q, work, fifo, scene, levers, grown, relative, spread) > 0) == valid
        answers.add(valid)
    assert answers == {True, False}
