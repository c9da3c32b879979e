"""Both checker backends against hand-built cases, and the motion/path semantics they share."""

from __future__ import annotations

import numpy as np
import pytest

from kgp.collision import BACKENDS, CollisionChecker, _bisection_order, interpolate
from kgp.errors import WorkspaceError
from kgp.robot import UR5E
from kgp.world.workspace import Box, Workspace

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
    frame = UR5E.link_frames(q)[3]  # forearm_link
    return (frame @ np.array([-0.3922 / 2, 0.0, 0.007, 1.0]))[:3]


def cube_beside_forearm(gap: float, half: float = 0.05) -> Box:
    """A cube on the world +x side of the upright forearm, ``gap`` [m] from its surface."""
    centre = forearm_midpoint(UPRIGHT) + np.array([FOREARM_RADIUS + gap + half, 0.0, 0.0])
    return Box("cube", tuple(centre), (2 * half,) * 3)


def test_the_upright_forearm_is_vertical():
    frame = UR5E.link_frames(UPRIGHT)[3]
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
    checker = make_checker(Workspace("empty", robot="ur5e"))
    folded = np.array([0.0, -np.pi / 2, 2.6, 0.524, 0.0, 0.0])
    assert not checker.is_valid(folded)
    assert ("upper_arm_link", "wrist_2_link") in {(a, b) for a, b, _ in checker.contacts(folded)}
    turned_away = folded.copy()
    turned_away[3] = -0.524
    assert checker.is_valid(turned_away)


def test_elbow_folded_into_the_shoulder(make_checker):
    checker = make_checker(Workspace("empty", robot="ur5e"))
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
        CollisionChecker(Workspace("empty", robot="ur5e"), backend="fcl")


@pytest.mark.parametrize("motion_check", ["sampled", "certified"])
def test_warm_up_counts_nothing_and_changes_no_answer(make_workspace, make_checker, motion_check, rng):
    if motion_check == "certified" and make_checker.backend != "fast":
        pytest.skip("certified motions are the fast backend's")
    checker = make_checker(make_workspace(cube_beside_forearm(0.0)), motion_check=motion_check)
    qs = checker.robot.sample(rng, 50)
    before = checker.is_valid_batch(qs), [checker.is_motion_valid(a, b) for a, b in zip(qs[:-1], qs[1:])]
    checks = checker.checks
    assert checker.warm_up() is checker
    assert checker.checks == checks
    after = checker.is_valid_batch(qs), [checker.is_motion_valid(a, b) for a, b in zip(qs[:-1], qs[1:])]
    np.testing.assert_array_equal(before[0], after[0])
    assert before[1] == after[1]


def test_joint_limits(make_checker):
    checker = make_checker(Workspace("empty", robot="ur5e"))
    assert not checker.is_valid([0.0, -np.pi / 2, 0.0, 0.0, 0.0, 3.2])
    assert not checker.is_valid([0.0] * 5)
    assert not checker.is_valid([np.nan] * 6)


def test_rows_outside_the_limits_or_not_finite_are_invalid_and_not_counted(make_checker, rng):
    checker = make_checker(Workspace("empty", robot="ur5e"))
    qs = checker.robot.sample(rng, 40)
    qs[1, 0], qs[2, 3], qs[3, 5], qs[4, 2] = np.nan, np.inf, -np.inf, checker.robot.upper[2] + 1e-12
    qs[5] = UPRIGHT
    qs[5, 0] = checker.robot.lower[0]  # on the limit: inside
    before = checker.checks
    ok = checker.is_valid_batch(qs)
    assert not ok[1:5].any() and ok[5]
    assert checker.checks - before == 36
    singles = [checker.is_valid(q) for q in qs]
    assert singles == ok.tolist() and checker.checks - before == 72


def test_motion_through_a_box_is_invalid_though_its_ends_are_valid(make_workspace, make_checker):
    start = UPRIGHT.copy()
    start[0] = -0.6
    goal = UPRIGHT.copy()
    goal[0] = 0.6
    # panning the upright arm sweeps the wrist round a circle: put a cube on it, half-way round
    flange = UR5E.link_frames(UPRIGHT)[7, :3, 3]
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


def test_the_kernels_bisection_order_is_the_tables():
    from kgp.geometry.motions import bisection_order

    for n in [*range(1, 300), 1257, 4000]:
        np.testing.assert_array_equal(bisection_order(n), _bisection_order(n))


@pytest.mark.parametrize("threads", [1, 2])
def test_one_motion_per_call_answers_and_counts_as_the_batch(make_workspace, rng, threads):
    """OMPL's path (one motion, limits and step count in one kernel call; the one-task parallel kernel
    when this process runs one numba thread) against the batch path, motion by motion: the same answers,
    the same states counted; ends outside the limits or NaN are invalid and count nothing."""
    import numba

    from kgp.geometry import scene

    checker = CollisionChecker(make_workspace(cube_beside_forearm(-0.01), Box("b", (0.3, 0.3, 0.4), (0.2, 0.3, 0.2))))
    before = scene._THREADS
    scene.set_threads(threads)
    try:
        free = checker.robot.sample(rng, 4000)
        free = free[checker.is_valid_batch(free)]
        a, b = free[:150], free[150:300]
        b = a + rng.uniform(0.0, 1.0, size=(150, 1)) * (b - a)  # short and long motions
        b[:5] = a[:5]  # no motion at all
        b[5, 2] = checker.robot.upper[2] + 1e-9  # an end just outside the limits
        b[6, 0] = np.nan
        answers = []
        for q0, q1 in zip(a, b):
            checks = checker.checks
            one = checker.is_motion_valid(q0, q1)
            answers.append(one)
            counted = checker.checks - checks
            assert one == checker.is_motion_valid_batch(q0[None], q1[None])[0]
            assert counted == checker.checks - checks - counted
            assert checker.is_motion_valid(list(q0), list(q1)) == one  # as OMPL's validator passes them
        assert 20 < sum(answers) < 140  # both answers, many times
    finally:
        scene.set_threads(numba.config.NUMBA_NUM_THREADS if before is None else before)
        scene._THREADS = before
    checker.close()


def test_motion_check_counts_every_state(make_checker):
    checker = make_checker(Workspace("empty", robot="ur5e"), resolution=0.01)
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


def _arm_workspace(make_workspace) -> Workspace:
    from kgp.world.arm import HumanArm

    return Workspace(name="with-arm", obstacles=make_workspace().obstacles, human=HumanArm(shoulder=(0.6, -0.6, 0.45)), robot="ur5e")


def _hand_on_the_flange() -> np.ndarray:
    """Arm joints (4, 3) [m]: the hand reaching to UPRIGHT's flange, the arm hanging from a shoulder beside it."""
    shoulder = UR5E.link_frames(UPRIGHT)[7, :3, 3] + np.array([0.0, -0.6, 0.0])
    return np.array([shoulder, shoulder + [0, 0.3, 0], shoulder + [0, 0.57, 0], shoulder + [0, 0.76, 0]])


def test_the_workers_arm_blocks_only_where_it_is(make_workspace, make_checker):
    checker = make_checker(_arm_workspace(make_workspace))
    assert checker.is_valid(UPRIGHT) and checker.human_joints is None  # a checker sees no arm
    armed = checker.with_human(_hand_on_the_flange())
    assert not armed.is_valid(UPRIGHT)
    assert armed.is_valid(UPRIGHT + np.array([np.pi / 2, 0, 0, 0, 0, 0]))  # panned away from the hand
    assert any(other.startswith("human:") for _, other, _ in armed.contacts(UPRIGHT))
    assert checker.is_valid(UPRIGHT) and not any(other.startswith("human:") for _, other, _ in checker.contacts(UPRIGHT))
    assert checker.with_human(None).is_valid(UPRIGHT)


def test_a_view_leaves_its_checker_alone_and_counts_its_own_checks(make_workspace, make_checker):
    checker = make_checker(_arm_workspace(make_workspace))
    joints = _hand_on_the_flange()
    armed = checker.with_human(joints)
    joints[:] = 0.0  # the caller's array is not the view's
    assert not armed.is_valid(UPRIGHT) and armed.human_joints[0, 0] != 0.0
    with pytest.raises(ValueError):
        armed.human_joints[0, 0] = 1.0  # read-only
    before = checker.checks
    armed.is_valid_batch(np.stack([UPRIGHT] * 3))
    assert armed.checks == 4 and checker.checks == before
    with armed:  # closing a view leaves the backend to its checker
        pass
    assert checker.is_valid(UPRIGHT) and not checker.with_human(_hand_on_the_flange()).is_motion_valid(UPRIGHT, UPRIGHT)


def test_views_at_two_poses_answer_as_fresh_checkers_do(make_workspace, make_checker):
    """Property (seeded): interleaving two views of one checker gives what a fresh checker per pose gives."""
    workspace = _arm_workspace(make_workspace)
    checker = make_checker(workspace)
    rng = np.random.default_rng(3)
    poses = [_hand_on_the_flange(), _hand_on_the_flange() + np.array([0.0, 0.0, -0.25])]
    views = [checker.with_human(pose) for pose in poses]
    qs = checker.robot.sample(rng, 60) * 0.4 + UPRIGHT
    got = np.array([[views[k].is_valid(q) for k in (0, 1)] for q in qs])
    for k, pose in enumerate(poses):
        fresh = make_checker(workspace).with_human(pose)
        np.testing.assert_array_equal(got[:, k], fresh.is_valid_batch(qs))
    assert got[:, 0].sum() != got[:, 1].sum() or not np.array_equal(got[:, 0], got[:, 1])  # the poses matter


def test_first_invalid_among_is_each_state_against_its_own_pose(make_workspace, make_checker):
    """Property (seeded): the index and the check count equal one view per state, checked in order."""
    checker = make_checker(_arm_workspace(make_workspace))
    rng = np.random.default_rng(4)
    base = _hand_on_the_flange()
    for _ in range(10):
        qs = UPRIGHT + rng.normal(0.0, 0.3, (12, 6))
        poses = base + rng.normal(0.0, 0.15, (12, 1, 3))
        expected, checks = None, 0
        for i, (q, pose) in enumerate(zip(qs, poses)):
            view = checker.with_human(pose)
            ok = view.is_valid(q)
            checks += view.checks
            if not ok:
                expected = i
                break
        before = checker.checks
        assert checker.first_invalid_among(qs, poses) == expected
        assert checker.checks - before == checks
    assert checker.first_invalid_among(np.zeros((0, 6)), np.zeros((0, 4, 3))) is None


def test_a_pose_changed_in_place_is_seen_by_the_backend(make_workspace, make_checker):
    """first_invalid_among passes the caller's rows; a backend must not answer from an old pose's shapes."""
    checker = make_checker(_arm_workspace(make_workspace))
    pose = _hand_on_the_flange()[None].copy()
    assert checker.first_invalid_among(UPRIGHT[None], pose) == 0
    pose[0] += np.array([0.0, 0.0, -5.0])  # far below the cell
    assert checker.first_invalid_among(UPRIGHT[None], pose) is None


def test_an_arm_pose_without_a_human_section_is_an_error(make_checker, make_workspace):
    from kgp.errors import InputError

    empty = make_checker(Workspace("empty", robot="ur5e"))
    with pytest.raises(WorkspaceError, match="no human section"):
        empty.with_human(np.zeros((4, 3)))
    with pytest.raises(WorkspaceError, match="no human section"):
        empty.first_invalid_among(UPRIGHT[None], np.zeros((1, 4, 3)))
    assert empty.with_human(None).is_valid(UPRIGHT)  # no arm: allowed anywhere
    with pytest.raises(InputError, match=r"shape \(4, 3\)"):
        make_checker(_arm_workspace(make_workspace)).with_human(np.zeros((3, 3)))
