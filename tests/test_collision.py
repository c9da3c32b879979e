"""Both checker backends against hand-built cases, and the motion/path semantics they share."""

from __future__ import annotations

import numpy as np
import pytest

from kgp.collision import BACKENDS, CollisionChecker, _bisection_order, interpolate
from kgp.errors import WorkspaceError
from kgp.robot import link_frames
from kgp.workspace import Box, Workspace

#: Upper arm and forearm straight up; the forearm axis is vertical.
UPRIGHT = np.array([0.0, -np.pi / 2, 0.0, 0.0, 0.0, 0.0])
FOREARM_RADIUS = 0.05


@pytest.fixture(params=BACKENDS)
def make_checker(request, make_checker):
    """The shared factory, once per backend."""

    def factory(workspace, **kwargs):
        return make_checker(workspace, backend=request.param, **kwargs)

    factory.backend = request.param
    return factory


def forearm_midpoint(q: np.ndarray) -> np.ndarray:
    frame = link_frames(q)[3]  # forearm_link
    return (frame @ np.array([-0.3922 / 2, 0.0, 0.007, 1.0]))[:3]


def cube_beside_forearm(gap: float, half: float = 0.05) -> Box:
    """A cube on the world +x side of the upright forearm, ``gap`` [m] from its surface."""
    centre = forearm_midpoint(UPRIGHT) + np.array([FOREARM_RADIUS + gap + half, 0.0, 0.0])
    return Box("cube", tuple(centre), (2 * half,) * 3)


def test_the_upright_forearm_is_vertical():
    frame = link_frames(UPRIGHT)[3]
    np.testing.assert_allclose(np.abs(frame[:3, 0]), [0, 0, 1], atol=1e-12)


def test_box_through_the_forearm_collides(make_workspace, make_checker):
    box = Box("pierce", tuple(forearm_midpoint(UPRIGHT)), (0.04, 0.04, 0.04))
    checker = make_checker(make_workspace(box))
    assert not checker.is_valid(UPRIGHT)
    assert ("forearm_link", "pierce") in {(a, b) for a, b, _ in checker.contacts(UPRIGHT)}


@pytest.mark.parametrize(("gap", "valid"), [(0.005, True), (0.001, True), (-0.002, False), (-0.01, False)])
def test_box_beside_the_forearm(make_workspace, make_checker, gap, valid):
    checker = make_checker(make_workspace(cube_beside_forearm(gap)))
    assert checker.is_valid(UPRIGHT) is valid


def test_self_colliding_wrist_pose(make_checker):
    checker = make_checker(Workspace("empty"))
    folded = np.array([0.0, -np.pi / 2, 2.6, 0.524, 0.0, 0.0])
    assert not checker.is_valid(folded)
    assert ("upper_arm_link", "wrist_2_link") in {(a, b) for a, b, _ in checker.contacts(folded)}
    turned_away = folded.copy()
    turned_away[3] = -0.524
    assert checker.is_valid(turned_away)


def test_elbow_folded_into_the_shoulder(make_checker):
    checker = make_checker(Workspace("empty"))
    assert not checker.is_valid([0.0, -np.pi / 2, np.pi, 0.0, 0.0, 0.0])


def test_base_resting_on_the_table_is_not_a_collision_but_the_wrist_on_it_is(make_workspace, make_checker):
    checker = make_checker(make_workspace())
    over_table = np.array([np.pi, 0.0, 0.0, 0.0, 0.0, 0.0])  # arm stretched out over the table
    assert checker.is_valid(over_table)  # lowest point 18 mm above the table top
    dipped = np.array([np.pi, 0.1, 0.0, 0.0, 0.0, 0.0])  # tilted down: the wrist into the table
    assert not checker.is_valid(dipped)
    assert any(other == "table" for _, other, _ in checker.contacts(dipped))


@pytest.mark.parametrize("backend", BACKENDS)
def test_box_cutting_into_the_base_is_rejected(make_workspace, backend):
    with pytest.raises(WorkspaceError, match="cuts .* mm into the robot base"):
        CollisionChecker(make_workspace(Box("wedge", (0.1, 0.0, 0.05), (0.1, 0.1, 0.1))), backend=backend)


@pytest.mark.parametrize(("backend", "depth", "rejected"), [
    ("fast", 0.0, False), ("fast", 0.0008, False), ("fast", 0.0015, True),
    # pybullet's base cylinder is the URDF's swept by its 1 mm margin: a box resting on it already reads 1 mm
    ("pybullet", 0.0, False), ("pybullet", 0.0008, True), ("pybullet", 0.0015, True),
])
def test_a_box_may_press_into_the_base_by_1_mm(make_workspace, backend, depth, rejected):
    """The base housing (r 0.075 m) beside a box whose face is ``depth`` [m] inside the cylinder."""
    box = Box("side", (0.075 - depth + 0.05, 0.0, 0.045), (0.1, 0.1, 0.05))
    workspace = make_workspace(box, table=False)
    if rejected:
        with pytest.raises(WorkspaceError, match="cuts .* mm into the robot base"):
            CollisionChecker(workspace, backend=backend)
    else:
        CollisionChecker(workspace, backend=backend).close()


def test_unknown_backend_names_the_allowed_ones():
    from kgp.errors import InputError

    with pytest.raises(InputError, match="allowed: fast, pybullet"):
        CollisionChecker(Workspace("empty"), backend="fcl")


def test_joint_limits(make_checker):
    checker = make_checker(Workspace("empty"))
    assert not checker.is_valid([0.0, -np.pi / 2, 0.0, 0.0, 0.0, 3.2])
    assert not checker.is_valid([0.0] * 5)
    assert not checker.is_valid([np.nan] * 6)


def test_motion_through_a_box_is_invalid_though_its_ends_are_valid(make_workspace, make_checker):
    start = UPRIGHT.copy()
    start[0] = -0.6
    goal = UPRIGHT.copy()
    goal[0] = 0.6
    # panning the upright arm sweeps the wrist round a circle: put a cube on it, half-way round
    flange = link_frames(UPRIGHT)[7, :3, 3]
    checker = make_checker(make_workspace(Box("cube", tuple(flange), (0.03, 0.03, 0.03))))
    assert checker.is_valid(start) and checker.is_valid(goal)
    assert not checker.is_valid(UPRIGHT)
    assert not checker.is_motion_valid(start, goal)
    assert checker.first_invalid_segment([start, goal]) == 0
    assert checker.is_path_valid([start, start + [0, 0, 0, 0, 0, 0.5]])


def test_interpolation_respects_the_resolution(rng):
    for _ in range(100):
        q0, q1 = rng.uniform(-3, 3, (2, 6))
        resolution = rng.uniform(0.005, 0.2)
        states = interpolate(q0, q1, resolution)
        np.testing.assert_array_equal(states[0], q0)
        np.testing.assert_allclose(states[-1], q1, atol=1e-12)
        assert np.max(np.abs(np.diff(states, axis=0))) <= resolution + 1e-12


def test_bisection_order_is_a_permutation():
    for n in range(1, 70):
        assert sorted(_bisection_order(n).tolist()) == list(range(1, n + 1))


def test_motion_check_counts_every_state(make_checker):
    checker = make_checker(Workspace("empty"), resolution=0.01)
    q0 = UPRIGHT
    q1 = UPRIGHT + np.array([0.5, 0, 0, 0, 0, 0])
    before = checker.checks
    assert checker.is_motion_valid(q0, q1)
    assert checker.checks - before == 50


def test_batch_agrees_with_single(make_workspace, make_checker, rng):
    checker = make_checker(make_workspace(cube_beside_forearm(-0.01)))
    qs = checker.robot.sample(rng, 200)
    np.testing.assert_array_equal(checker.is_valid_batch(qs), [checker.is_valid(q) for q in qs])


def test_checkers_are_independent(make_workspace, make_checker):
    """Each checker has its own pybullet client: two scenes do not leak into each other."""
    blocked = make_checker(make_workspace(Box("pierce", tuple(forearm_midpoint(UPRIGHT)), (0.04,) * 3)))
    free = make_checker(make_workspace())
    assert not blocked.is_valid(UPRIGHT) and free.is_valid(UPRIGHT)


def test_the_workers_arm_blocks_only_where_it_is(make_workspace, make_checker):
    from kgp.human import HumanArm

    arm = HumanArm(shoulder=(0.6, -0.6, 0.45))
    base = make_workspace()
    workspace = Workspace(name="with-arm", obstacles=base.obstacles, human=arm)
    checker = make_checker(workspace)
    assert checker.is_valid(UPRIGHT) and checker.human_joints is None  # parked at first
    flange = link_frames(UPRIGHT)[7, :3, 3]
    # the hand reaching to the robot's flange, the arm hanging from a shoulder beside it
    shoulder = flange + np.array([0.0, -0.6, 0.0])
    joints = np.array([shoulder, shoulder + [0, 0.3, 0], shoulder + [0, 0.57, 0], shoulder + [0, 0.76, 0]])
    checker.set_human(joints)
    assert not checker.is_valid(UPRIGHT)
    assert checker.is_valid(UPRIGHT + np.array([np.pi / 2, 0, 0, 0, 0, 0]))  # panned away from the hand
    checker.set_human(None)
    assert checker.is_valid(UPRIGHT)


def test_set_human_without_a_human_section_is_an_error(make_checker):
    with pytest.raises(WorkspaceError, match="no human section"):
        make_checker(Workspace("empty")).set_human(np.zeros((4, 3)))
