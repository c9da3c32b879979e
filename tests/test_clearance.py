"""The training-time clearance penalty: torch kinematics, box distances and agreement with the checker."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.learning.clearance import chain_frames, penetration, sphere_centres, sphere_radii
from kgp.learning.distances import box_arrays, box_signed_distance
from kgp.robot import CAPSULES, LINK_NAMES, UR5E
from kgp.world.workspace import Box, load_workspace


def test_torch_kinematics_equal_the_numpy_ones(rng):
    q = rng.uniform(-np.pi, np.pi, (50, 6))
    base = np.array([0.2, -0.1, 0.05])
    ours = chain_frames(torch.tensor(q), torch.tensor(base), robot=UR5E).numpy()
    np.testing.assert_allclose(ours, UR5E.link_frames(q, base), atol=1e-12)


def test_spheres_lie_on_the_capsule_axes_and_cover_them_densely(rng):
    q = rng.uniform(-np.pi, np.pi, (5, 6))
    centres = sphere_centres(torch.tensor(q), robot=UR5E).numpy()
    radii = sphere_radii(torch.float64, robot=UR5E).numpy()
    frames = UR5E.link_frames(q)
    index = 0
    for capsule in CAPSULES:
        frame = frames[:, LINK_NAMES.index(capsule.link)]
        ends = [frame[:, :3, :3] @ np.asarray(p) + frame[:, :3, 3] for p in (capsule.p0, capsule.p1)]
        count = 0
        while index + count < len(radii) and radii[index + count] == capsule.radius:
            here = centres[:, index + count]
            # on the segment: distance to both ends adds up to its length
            np.testing.assert_allclose(np.linalg.norm(here - ends[0], axis=1) + np.linalg.norm(here - ends[1], axis=1),
                                       np.linalg.norm(ends[1] - ends[0], axis=1), atol=1e-9)
            count += 1
            if np.allclose(here, ends[1], atol=1e-12):
                break
        mine = centres[:, index:index + count]
        assert np.allclose(mine[:, 0], ends[0], atol=1e-12) and np.allclose(mine[:, -1], ends[1], atol=1e-12)
        gaps = np.linalg.norm(np.diff(mine, axis=1), axis=-1)
        assert np.all(gaps <= 0.5 * capsule.radius + 1e-9)
        index += count
    assert index == len(radii)


def test_box_distance_matches_a_brute_force_one(rng):
    box = Box("b", center=(0.3, -0.2, 0.1), size=(0.4, 0.2, 0.3), rpy=(0.3, -0.5, 1.1))
    points = rng.uniform(-1.0, 1.0, (400, 3))
    f64 = dict(dtype=torch.float64)
    ours = box_signed_distance(torch.tensor(points)[None], torch.tensor(box.center, **f64)[None, None],
                               torch.tensor(box.rotation, **f64)[None, None],
                               torch.tensor(box.size, **f64)[None, None] / 2)[0, :, 0].numpy()
    local = (points - np.asarray(box.center)) @ box.rotation
    half = np.asarray(box.size) / 2
    nearest = np.clip(local, -half, half)
    outside = np.linalg.norm(local - nearest, axis=1)
    inside = -np.min(half - np.abs(local), axis=1)
    expected = np.where(box.contains(points), inside, outside)
    np.testing.assert_allclose(ours, expected, atol=1e-12)


@pytest.mark.parametrize("name", ["ws01", "ws07"])
def test_no_penalty_with_a_5_mm_margin_means_no_box_contact(name, rng):
    """On random configurations the spheres agree with the pybullet checker: where they keep
    5 mm off every box, the checker finds no robot-box contact; and a positive penalty without
    margin is (almost) always a contact."""
    workspace = load_workspace(SHIPPED / "train" / f"{name}.yaml")
    q = rng.uniform(-np.pi, np.pi, (600, 6))
    arrays = [torch.as_tensor(a) for a in box_arrays([workspace])]
    n = len(q)
    base, centre, rotation, half, mask = (a.expand(n, *a.shape[1:]) for a in arrays)
    qt = torch.tensor(q)
    clear5 = penetration(qt, base, centre, rotation, half, mask, margin=0.005, robot=UR5E).numpy() == 0
    touching = penetration(qt, base, centre, rotation, half, mask, margin=0.0, robot=UR5E).numpy() > 0
    names = {box.name for box in workspace.obstacles}
    with CollisionChecker(workspace) as checker:
        box_contact = np.array([any(other in names for _, other, _ in checker.contacts(x)) for x in q])
    assert box_contact.any() and clear5.any()
    assert not np.any(clear5 & box_contact)
    assert np.mean(box_contact[touching]) > 0.98


def test_the_penalty_has_a_gradient_that_pushes_out_of_the_boxes(rng):
    workspace = load_workspace(SHIPPED / "train" / "ws01.yaml")
    arrays = [torch.as_tensor(a) for a in box_arrays([workspace])]
    q = torch.tensor(rng.uniform(-np.pi, np.pi, (200, 6)), requires_grad=True)
    base, centre, rotation, half, mask = (a.expand(len(q), *a.shape[1:]) for a in arrays)
    value = penetration(q, base, centre, rotation, half, mask, robot=UR5E)
    inside = value > 0
    assert inside.sum() > 20
    value.sum().backward()
    direction = q.grad / q.grad.norm(dim=1, keepdim=True).clamp(min=1e-12)
    stepped = (q - 1e-3 * direction).detach()
    after = penetration(stepped, base, centre, rotation, half, mask, robot=UR5E)
    assert torch.all(after[inside] < value[inside].detach())


def test_segment_distance_matches_a_dense_sampling_of_the_segment(rng):
    from kgp.learning.distances import segment_distance

    points = rng.uniform(-1, 1, (1, 50, 3))
    a, b = rng.uniform(-1, 1, (1, 2, 3)), rng.uniform(-1, 1, (1, 2, 3))
    ours = segment_distance(torch.tensor(points), torch.tensor(a), torch.tensor(b))[0].numpy()
    s = np.linspace(0, 1, 20001)
    for j in range(2):
        samples = a[0, j] + s[:, None] * (b[0, j] - a[0, j])
        brute = np.linalg.norm(points[0][:, None] - samples[None], axis=-1).min(axis=1)
        np.testing.assert_allclose(ours[:, j], brute, atol=1e-4)


def test_the_worker_arm_counts_where_it_touches_the_robot(rng):
    from kgp.human import HumanArm
    from kgp.learning.clearance import human_penetration
    from kgp.robot import UR5E

    q = np.array([[0.3, -1.2, 1.4, -1.8, -1.57, 0.0]])
    flange = UR5E.joint_positions(q[0])[-1]
    radii = torch.tensor(HumanArm(shoulder=(0.0, 0.0, 0.0)).radii)
    far = torch.tensor([[[2.0, 2.0, 1.0], [2.3, 2.0, 1.0], [2.6, 2.0, 1.0], [2.8, 2.0, 1.0]]])
    near = far.clone()
    near[0, 3] = torch.tensor(flange)  # the hand tip on the flange
    near[0, 2] = torch.tensor(flange + np.array([0.0, 0.19, 0.0]))
    base = torch.zeros(1, 3)
    assert float(human_penetration(torch.tensor(q), base, far, radii, robot=UR5E)) == 0.0
    assert float(human_penetration(torch.tensor(q), base, near, radii, robot=UR5E)) > 0.0


def test_the_self_collision_penalty_fires_only_where_the_checker_sees_a_self_collision(rng):
    from kgp.learning.clearance import self_penetration
    from kgp.world.workspace import Workspace

    q = rng.uniform(-np.pi, np.pi, (800, 6))
    penalty = self_penetration(torch.tensor(q), robot=UR5E).numpy()
    with CollisionChecker(Workspace(name="empty", obstacles=(), robot="ur5e")) as checker:
        valid = checker.is_valid_batch(q)
    assert (penalty > 0).sum() > 50
    assert not np.any((penalty > 0) & valid)  # the spheres lie inside the capsules
    assert np.mean(penalty[~valid] > 0) > 0.9  # the rest involve the base housing, which has no spheres
