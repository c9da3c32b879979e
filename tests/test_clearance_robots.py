"""The clearance spheres of any robot kgp loads (kgp.learning.clearance.sphere_model): the UR5e's are today's to
the bit, another robot's lie on its URDF capsules (checked through kgp.robot's own forward kinematics),
and the penalty agrees with the checker (no penalty at the margin: no contact; self-penalty: the
checker sees a self-collision)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from conftest import REPO, SHIPPED
from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.geometry.urdf import read_urdf
from kgp.learning.clearance import penetration, self_penetration, sphere_centres, sphere_model, sphere_radii
from kgp.learning.distances import obstacle_arrays
from kgp.robot import CAPSULES, LINK_NAMES, UR5E, get_robot
from kgp.robot.model import _FIXED
from kgp.world.workspace import Box, Cylinder, Sphere, Workspace, load_workspace

ARM6 = str(REPO / "tests" / "assets" / "arm6.urdf")


# -- the UR5e: a copy of the spheres and the torch kinematics before kgp.learning.clearance knew other robots --
def _spheres_before():
    links, centres, radii = [], [], []
    for capsule in CAPSULES:
        p0, p1 = np.asarray(capsule.p0), np.asarray(capsule.p1)
        count = max(1, math.ceil(np.linalg.norm(p1 - p0) / (0.5 * capsule.radius) - 1e-9))
        for s in np.linspace(0.0, 1.0, count + 1):
            links.append(LINK_NAMES.index(capsule.link))
            centres.append(p0 + s * (p1 - p0))
            radii.append(capsule.radius)
    links = np.asarray(links)
    i, j = np.triu_indices(len(links), k=1)
    keep = np.abs(links[i] - links[j]) >= 2
    return links, np.asarray(centres), np.asarray(radii), i[keep], j[keep]


def _centres_before(q: torch.Tensor, base: torch.Tensor) -> torch.Tensor:
    batch = q.shape[0]
    fixed = torch.as_tensor(_FIXED, dtype=q.dtype)
    current = torch.eye(4, dtype=q.dtype).expand(batch, 4, 4)
    offset = torch.zeros(batch, 4, 4, dtype=q.dtype)
    offset[:, :3, 3] = base.to(q).expand(batch, 3)
    current = current + offset
    frames = [current]
    c, s = torch.cos(q), torch.sin(q)
    zero, one = torch.zeros_like(c[:, 0]), torch.ones_like(c[:, 0])
    for k in range(6):
        rz = torch.stack([torch.stack([c[:, k], -s[:, k], zero, zero], dim=-1), torch.stack([s[:, k], c[:, k], zero, zero], dim=-1),
                          torch.stack([zero, zero, one, zero], dim=-1), torch.stack([zero, zero, zero, one], dim=-1)], dim=-2)
        current = current @ rz
        frames.append(current)
        current = current @ fixed[k]
    frames.append(current)
    links, centres, _, _, _ = _spheres_before()
    picked = torch.stack(frames, dim=1)[:, torch.as_tensor(links)]
    local = torch.as_tensor(centres, dtype=q.dtype)
    return (picked[..., :3, :3] @ local.unsqueeze(-1)).squeeze(-1) + picked[..., :3, 3]


def test_the_ur5e_spheres_chain_and_pairs_are_todays_bit_for_bit():
    model = sphere_model(UR5E)
    links, centres, radii, pair_i, pair_j = _spheres_before()
    assert model.root is None and np.array_equal(model.fixed, _FIXED)
    for ours, before in ((model.links, links), (model.centres, centres), (model.radii, radii), (model.pair_i, pair_i),
                         (model.pair_j, pair_j)):
        assert ours.dtype == before.dtype and np.array_equal(ours, before)
    assert sphere_model("ur5e") is model and sphere_model(get_robot("ur5e")) is model


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32])
def test_the_ur5e_torch_penalty_is_todays_bit_for_bit(dtype, rng):
    q = torch.tensor(rng.uniform(-np.pi, np.pi, (300, 6)), dtype=dtype)
    base = torch.tensor([0.1, -0.2, 0.05], dtype=dtype)
    before = _centres_before(q, base)
    assert torch.equal(sphere_centres(q, base, robot=UR5E), before)
    workspace = load_workspace(SHIPPED / "train" / "ws01.yaml")
    arrays = [torch.as_tensor(a) for a in obstacle_arrays([workspace])]
    b, c, r, h, mask, kind = (a.expand(len(q), *a.shape[1:]) for a in arrays)
    b, c, r, h = (a.to(dtype) for a in (b, c, r, h))
    from kgp.learning.distances import obstacle_signed_distance

    reach = torch.as_tensor(_spheres_before()[2], dtype=dtype)[None, :, None] + 0.02 - obstacle_signed_distance(
        _centres_before(q, b), c, r, h, kind)
    expected = (reach.clamp(min=0.0) ** 2 * mask.unsqueeze(1).to(dtype)).sum(dim=(1, 2))
    assert torch.equal(penetration(q, b, c, r, h, mask, 0.02, kind=kind, robot=UR5E), expected)


def _world_capsules(robot, q: np.ndarray, base) -> list[tuple[str, np.ndarray, np.ndarray, float]]:
    """(link, p0 (B, 3), p1 (B, 3), radius) of each moving capsule in the world, through kgp.robot's FK and the URDF."""
    model = read_urdf(robot.urdf_path, strict=False)
    frames = robot.link_frames(q, base)
    out = []
    for capsule in model.capsules:
        name = model.links[capsule.link]
        if name == robot.link_names[0]:
            continue
        frame = frames[:, robot.link_names.index(name)]  # every shaped link of these robots is on the chain
        ends = [frame[:, :3, :3] @ np.asarray(p) + frame[:, :3, 3] for p in (capsule.p0, capsule.p1)]
        out.append((name, ends[0], ends[1], capsule.radius))
    return out


@pytest.mark.parametrize("name", ["ur5", "ur5e", ARM6])
def test_the_spheres_lie_on_the_robots_capsules_and_cover_them(name, rng):
    """Independent of the sphere chain: kgp.robot's FK (DH or URDF joints) and the URDF's shapes."""
    robot = get_robot(name)
    q = robot.sample(rng, 20)
    base = np.array([0.3, -0.1, 0.2])
    centres = sphere_centres(torch.tensor(q), torch.tensor(base), robot=robot).numpy()
    radii = sphere_radii(torch.float64, robot=robot).numpy()
    index = 0
    for _, p0, p1, radius in _world_capsules(robot, q, base):
        length = float(np.linalg.norm(p1[0] - p0[0]))
        count = 1 if length < 1e-12 else max(1, math.ceil(length / (0.5 * radius) - 1e-9)) + 1
        mine = centres[:, index:index + count]
        assert np.all(radii[index:index + count] == radius)
        # the URDF writes pi/2 to 9 decimals and capsules as origin + rpy + length: 1e-8 m
        np.testing.assert_allclose(mine[:, 0], p0, atol=1e-8)
        np.testing.assert_allclose(mine[:, -1], p1, atol=1e-8)
        along = np.linalg.norm(mine - p0[:, None], axis=-1) + np.linalg.norm(mine - p1[:, None], axis=-1)
        np.testing.assert_allclose(along, length + 0 * along, atol=1e-8)  # on the segment
        assert np.all(np.linalg.norm(np.diff(mine, axis=1), axis=-1) <= 0.5 * radius + 1e-9)
        index += count
    assert index == len(radii)


@pytest.mark.parametrize("name", ["ur5", ARM6])
def test_the_self_pairs_are_the_checkers(name):
    robot = get_robot(name)
    model = read_urdf(robot.urdf_path, strict=False)
    spheres = sphere_model(robot)
    urdf_link = {}
    index = 0
    for capsule in model.capsules:
        if capsule.link == 0:
            continue
        length = float(np.linalg.norm(np.asarray(capsule.p1) - capsule.p0))
        count = 1 if length == 0 else max(1, math.ceil(length / (0.5 * capsule.radius) - 1e-9)) + 1
        for k in range(index, index + count):
            urdf_link[k] = capsule.link
        index += count
    tested = set(model.self_pairs())
    pairs = {(int(i), int(j)) for i, j in zip(spheres.pair_i, spheres.pair_j)}
    expected = {(i, j) for i in range(index) for j in range(i + 1, index)
                if tuple(sorted((urdf_link[i], urdf_link[j]))) in tested}
    assert pairs == expected and len(pairs) > 100


def cell(robot: str) -> Workspace:
    return Workspace("other-robot", robot=robot, obstacles=(
        Box("table", (0.0, 0.0, -0.05), (1.6, 1.6, 0.1)),
        Box("pillar", (0.45, 0.0, 0.35), (0.12, 0.12, 0.7)),
        Box("shelf", (-0.3, 0.45, 0.4), (0.4, 0.2, 0.05), (0.0, 0.0, 0.5)),
        Cylinder("post", (-0.4, -0.35, 0.3), 0.08, 0.6, (0.3, 0.0, 0.0)),
        Sphere("ball", (0.3, -0.4, 0.45), 0.12),
    ))


@pytest.mark.parametrize("name", ["ur5", ARM6])
@pytest.mark.parametrize("backend", ["fast", "pybullet"])
def test_no_penalty_at_the_margin_never_comes_with_a_checker_contact(name, backend):
    """Seeded random configurations: where the spheres keep 5 mm off every obstacle the checker finds
    no robot-obstacle contact; a positive self-penalty (no margin) is always a self-collision."""
    rng = np.random.default_rng(21)
    workspace = cell(name)
    robot = get_robot(name)
    q = robot.sample(rng, 500)
    arrays = [torch.as_tensor(a) for a in obstacle_arrays([workspace])]
    base, centre, rotation, half, mask, kind = (a.expand(len(q), *a.shape[1:]) for a in arrays)
    qt = torch.tensor(q)
    clear5 = penetration(qt, base, centre, rotation, half, mask, margin=0.005, kind=kind, robot=robot).numpy() == 0
    touching = penetration(qt, base, centre, rotation, half, mask, margin=0.0, kind=kind, robot=robot).numpy() > 0
    selfish = self_penetration(qt, robot=robot).numpy() > 0
    names = {o.name for o in workspace.obstacles}
    with CollisionChecker(workspace, backend=backend) as checker:
        contacts = [checker.contacts(x) for x in q]
        valid = checker.is_valid_batch(q)
    obstacle_contact = np.array([any(other in names for _, other, _ in found) for found in contacts])
    assert obstacle_contact.sum() > 50 and clear5.sum() > 50 and selfish.sum() > 5
    assert not np.any(clear5 & obstacle_contact)
    assert np.mean(obstacle_contact[touching]) > 0.95
    assert not np.any(selfish & valid)


def test_a_robot_with_a_box_on_a_moving_link_is_refused_in_one_line(tmp_path):
    text = (REPO / "tests" / "assets" / "arm6.urdf").read_text().replace(
        '<geometry><capsule radius="0.045" length="0.35"/></geometry>', '<geometry><box size="0.09 0.09 0.35"/></geometry>')
    (tmp_path / "boxy.urdf").write_text(text)
    with pytest.raises(InputError, match="link 'link3' has a <box> collision shape") as info:
        sphere_model(get_robot(str(tmp_path / "boxy.urdf")))
    assert "\n" not in str(info.value)
