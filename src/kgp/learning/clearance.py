"""A differentiable clearance penalty: how far the robot's capsules reach into the obstacles (torch).

Training with it (``kgp train --clearance W``) adds to the paper's imitation
loss ``W`` times, per predicted configuration, the sum over the robot's
collision spheres and the workspace's obstacles of ``relu(r + margin - d)^2``
[m^2], ``d`` the signed distance from a sphere's centre to a box, a solid
cylinder or a ball (:func:`obstacle_signed_distance`), ``r`` its radius; with the worker's arm in the data (``/problems/human``), its three
capsules count as well (distance from a sphere's centre to a capsule's axis,
less the capsule's radius). The oracle's paths graze obstacles (median smallest clearance 10 mm
on the test split, a quarter under 2 mm), so a prediction a few hundredths
of a radian off lands in a box; the penalty pulls predictions away from
boxes where imitation alone cannot tell a side (docs/model.md measures it).

Each robot's collision capsules (:class:`SphereModel`: the UR robots' :data:`kgp.robot.CAPSULES`
and :data:`kgp.robot.UR5_CAPSULES`, a URDF robot's ``<capsule>`` and ``<sphere>`` shapes) are
covered by spheres of their radius centred along their axes, at most half a radius apart: their
union lies inside the capsule and misses at most 3.2% of its radius (1.9 mm on the UR5e's upper
arm) between two spheres. The shapes of the root link (and of links fixed to it, a pedestal) never
move: they have no spheres (the UR5e's base housing has none), since against an obstacle they would
add a constant no joint can change; the arm touching them is left to the checker. A robot with a box or
a cylinder on a moving link is refused in one line (the fast checker refuses it too).

Forward kinematics (:func:`chain_frames`) is :meth:`kgp.robot.Robot.link_frames` written in torch:
the DH product for the UR robots (tested equal to it), the URDF's joint origins and axes otherwise.
The functions that place spheres take ``robot`` (a :class:`~kgp.robot.Robot`, its name or its
:class:`SphereModel`), always given: no function here assumes a robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import torch

from kgp.errors import InputError
from kgp.learning.distances import obstacle_signed_distance, segment_distance
from kgp.robot import CAPSULES, UR5_CAPSULES, Robot, get_robot
from kgp.world.tool import Tool

#: Largest distance between neighbouring spheres, as a fraction of the capsule radius.
SPACING = 0.5
#: The shipped robots' capsules, the values their URDFs are written from (tools/make_ur5e_urdf.py):
#: exact, where the URDF's origin and rpy would round them.
_SHIPPED_CAPSULES = {"ur5e": CAPSULES, "ur5": UR5_CAPSULES}


@dataclass(frozen=True, eq=False)
class SphereModel:
    """A robot's collision spheres and the chain of frames that carries them.

    Frame 0 is ``T(base) @ root``; frame ``i + 1`` (i = 0..5) is joint i's frame turned by q_i about
    its local z, ``frame_i @ fixed[i - 1] @ Rz(q_i)`` (``fixed[-1]`` read as the identity); frame 7
    is ``frame_6 @ fixed[5]``, the tool frame. For the UR robots these are the URDF link frames
    (the DH product, ``root`` None). For a URDF robot joint i's frame has its origin on the joint
    and its z along the joint's axis: a fixed rotation ``A_i`` (``A_i z = axis``) is composed into
    the transform before the joint and undone in the next one and in the spheres' coordinates, so
    the kernels turn about z for every robot.

    Attributes:
        robot: the robot's name (:attr:`kgp.robot.Robot.name`).
        root: (4, 4) frame 0 in the root link's frame, or None (the identity).
        fixed: (6, 4, 4) the fixed transforms between the frames.
        links: (P,) int64, the frame that carries each sphere (1..7; 0 never: the root has none).
        centres: (P, 3) [m] sphere centres in their frame; radii: (P,) [m].
        pair_i, pair_j: (S,) int64, the sphere pairs (i < j) on links the checker tests against
            each other (every pair but parent and child, pybullet's rule).
        pair_gap: (S,) [m] the clearance of a pair whose distance never changes (both spheres on the
            axes of the joints between them; inf for the others). Such a pair can never collide, but
            where its gap is under the self margin it would add a constant the projection cannot
            remove (the UR5's forearm and wrist 2: 3 mm): :meth:`pair_margins` caps its margin.
    """

    robot: str
    root: np.ndarray | None
    fixed: np.ndarray
    links: np.ndarray
    centres: np.ndarray
    radii: np.ndarray
    pair_i: np.ndarray
    pair_j: np.ndarray
    pair_gap: np.ndarray

    def pair_margins(self, margin: float) -> np.ndarray:
        """The self margin [m] of each pair, (S,): ``margin``, or 1 um less than the gap of a pair whose
        distance never changes where that is smaller (so its term is 0, not a constant)."""
        return np.minimum(margin, self.pair_gap - 1e-6)

    def root_frame(self, base) -> np.ndarray:
        """Frame 0 for the root link at ``base`` [m] (3,): (4, 4)."""
        frame = np.eye(4)
        frame[:3, 3] = np.asarray(base, dtype=float)
        return frame if self.root is None else frame @ self.root


def _cover(p0: np.ndarray, p1: np.ndarray, radius: float) -> np.ndarray:
    """Centres (n, 3) of the spheres covering the capsule p0-p1 (one for a sphere, p0 = p1)."""
    length = float(np.linalg.norm(p1 - p0))
    if length == 0.0:
        return p0[None].copy()
    count = max(1, math.ceil(length / (SPACING * radius) - 1e-9))
    return np.stack([p0 + s * (p1 - p0) for s in np.linspace(0.0, 1.0, count + 1)])


def _along_z(axis: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) that takes z to the unit ``axis`` (the identity for z itself)."""
    axis = np.asarray(axis, dtype=float)
    if np.array_equal(axis, [0.0, 0.0, 1.0]):
        return np.eye(3)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, axis)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(axis, x), axis])


def _homogeneous(rotation: np.ndarray, translation=(0.0, 0.0, 0.0)) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = rotation, translation
    return out


def _pairs(urdf_links: np.ndarray, model) -> tuple[np.ndarray, np.ndarray]:
    """Sphere index pairs (i, j), i < j, whose URDF links ``urdf_links`` (P,) the checker tests against each other."""
    tested = set(model.self_pairs())
    i, j = np.triu_indices(len(urdf_links), k=1)
    keep = np.array([(min(a, b), max(a, b)) in tested for a, b in zip(urdf_links[i], urdf_links[j])], dtype=bool)
    return i[keep], j[keep]


def _refuse_others(robot: Robot, model) -> None:
    moving = [(link, tag) for link, tag in model.others if link != model.links[0]]
    if moving:
        link, tag = moving[0]
        raise InputError(f"robot {robot.name!r}: link {link!r} has a <{tag}> collision shape; the clearance spheres "
                         "(the neural planners' repair, kgp train --clearance) cover capsules and spheres only")


def _dh_model(robot: Robot, model, tool: Tool | None = None) -> SphereModel:
    """The UR robots: DH frames (the URDF link frames), the capsules of kgp.robot (or of the URDF), the tool's on tool0."""
    if robot.name in _SHIPPED_CAPSULES:
        capsules = [(c.link, np.asarray(c.p0), np.asarray(c.p1), c.radius) for c in _SHIPPED_CAPSULES[robot.name]]
        capsules += [(robot.link_names[-1], p0, p1, radius) for p0, p1, radius in (tool.capsules() if tool else ())]
    else:
        capsules = [(model.links[c.link], np.asarray(c.p0), np.asarray(c.p1), c.radius) for c in model.capsules]
    links, centres, radii, urdf = [], [], [], []
    for link, p0, p1, radius in capsules:
        if link == robot.link_names[0]:
            continue
        for centre in _cover(p0, p1, radius):
            links.append(robot.link_names.index(link))
            urdf.append(model.links.index(link))
            centres.append(centre)
            radii.append(radius)
    pair_i, pair_j = _pairs(np.asarray(urdf), model)
    return _with_gaps(SphereModel(robot.name, None, robot._fixed, np.asarray(links), np.asarray(centres), np.asarray(radii),
                                  pair_i, pair_j, np.zeros(0)), robot)


def _urdf_model(robot: Robot, model) -> SphereModel:
    """A URDF robot: each joint's frame turned so that its axis is z (:class:`SphereModel`)."""
    by_child = {joint.child: joint for joint in model.joints}

    def carrier(link: int) -> tuple[int, np.ndarray]:
        """(the root or the child link of a moving joint that ``link`` is fixed to, the transform from its frame)."""
        offset = np.eye(4)
        while link in by_child and by_child[link].kind == "fixed":
            joint = by_child[link]
            offset = _homogeneous(joint.rotation, joint.translation) @ offset
            link = joint.parent
        return link, offset

    moving = [model.links.index(name) for name in robot.link_names[1:7]]
    align = [_homogeneous(_along_z(by_child[child].axis)) for child in moving]
    before = []  # joint i's (turned) frame in the frame of the link that carries its parent
    for i, child in enumerate(moving):
        joint = by_child[child]
        _, offset = carrier(joint.parent)
        before.append(offset @ _homogeneous(joint.rotation, joint.translation) @ align[i])
    tool = carrier(model.links.index(robot.link_names[7]))[1]
    fixed = np.stack([align[i].T @ before[i + 1] for i in range(5)] + [align[5].T @ tool])
    frame_of = {child: i + 1 for i, child in enumerate(moving)}
    links, centres, radii, urdf = [], [], [], []
    for capsule in model.capsules:
        host, offset = carrier(capsule.link)
        if host == 0:
            continue  # the root's shapes never move (module docstring)
        to_frame = align[frame_of[host] - 1].T @ offset
        for centre in _cover(np.asarray(capsule.p0), np.asarray(capsule.p1), capsule.radius):
            links.append(frame_of[host])
            urdf.append(capsule.link)
            centres.append(to_frame[:3, :3] @ centre + to_frame[:3, 3])
            radii.append(capsule.radius)
    pair_i, pair_j = _pairs(np.asarray(urdf, dtype=np.int64), model)
    spheres = SphereModel(robot.name, before[0], fixed, np.asarray(links, dtype=np.int64), np.asarray(centres).reshape(-1, 3),
                          np.asarray(radii, dtype=float), pair_i, pair_j, np.zeros(0))
    return _with_gaps(spheres, robot)


def _with_gaps(spheres: SphereModel, robot: Robot) -> SphereModel:
    """``spheres`` with :attr:`SphereModel.pair_gap`: a pair's distance is taken as constant where it stays
    within 1e-9 m over 64 seeded random configurations (one that moves does so by far more)."""
    q = robot.sample(np.random.default_rng(0), 64)
    centres = sphere_centres(torch.as_tensor(q), robot=spheres).numpy()
    distance = np.linalg.norm(centres[:, spheres.pair_i] - centres[:, spheres.pair_j], axis=-1)
    fixed = distance.max(axis=0) - distance.min(axis=0) < 1e-9
    gap = distance.min(axis=0) - spheres.radii[spheres.pair_i] - spheres.radii[spheres.pair_j]
    return replace(spheres, pair_gap=np.where(fixed, gap, np.inf))


@lru_cache(maxsize=32)
def _sphere_model(name: str, tool: Tool | None = None) -> SphereModel:
    from kgp.geometry.urdf import read_urdf  # only on first use

    robot = get_robot(name)
    if tool is None:
        model = read_urdf(robot.urdf_path, strict=False)
    else:  # the checkers' model: the tool's capsules on the tool frame's link
        from kgp.backends.model import tool_urdf

        model = read_urdf(tool_urdf(robot, tool), strict=False)
    _refuse_others(robot, model)
    return _dh_model(robot, model, tool) if robot.dh is not None else _urdf_model(robot, model)


def sphere_model(robot: Robot | SphereModel | str, tool: Tool | None = None) -> SphereModel:
    """The :class:`SphereModel` of ``robot`` (a Robot or its name; a SphereModel: itself)
    with ``tool``'s capsules on the tool frame where given (:mod:`kgp.backends.model`), built once per robot and tool.

    Raises:
        InputError: the robot has a box or a cylinder on a moving link (one line).
    """
    if isinstance(robot, SphereModel):
        return robot
    return _sphere_model(robot if isinstance(robot, str) else robot.name, tool)


def chain_frames(q: torch.Tensor, base: torch.Tensor | None = None, *,
                 robot: Robot | SphereModel | str) -> torch.Tensor:
    """The frames of :class:`SphereModel` (for the UR robots the URDF link frames), (B, 8, 4, 4), for
    configurations (B, 6) [rad]; base (B, 3) or (3,) [m]."""
    spheres = sphere_model(robot)
    batch = q.shape[0]
    fixed = torch.as_tensor(spheres.fixed, dtype=q.dtype, device=q.device)
    current = torch.eye(4, dtype=q.dtype, device=q.device).expand(batch, 4, 4)
    if base is not None:
        offset = torch.zeros(batch, 4, 4, dtype=q.dtype, device=q.device)
        offset[:, :3, 3] = base.to(q).expand(batch, 3)
        current = current + offset
    if spheres.root is not None:
        current = current @ torch.as_tensor(spheres.root, dtype=q.dtype, device=q.device)
    frames = [current]
    c, s = torch.cos(q), torch.sin(q)
    zero, one = torch.zeros_like(c[:, 0]), torch.ones_like(c[:, 0])
    for i in range(6):
        rz = torch.stack([
            torch.stack([c[:, i], -s[:, i], zero, zero], dim=-1),
            torch.stack([s[:, i], c[:, i], zero, zero], dim=-1),
            torch.stack([zero, zero, one, zero], dim=-1),
            torch.stack([zero, zero, zero, one], dim=-1),
        ], dim=-2)
        current = current @ rz
        frames.append(current)
        current = current @ fixed[i]
    frames.append(current)
    return torch.stack(frames, dim=1)


def sphere_centres(q: torch.Tensor, base: torch.Tensor | None = None, *,
                   robot: Robot | SphereModel | str) -> torch.Tensor:
    """World centres [m] of the collision spheres, (B, P, 3)."""
    spheres = sphere_model(robot)
    frames = chain_frames(q, base, robot=robot)[:, torch.as_tensor(spheres.links)]  # (B, P, 4, 4)
    local = torch.as_tensor(spheres.centres, dtype=q.dtype, device=q.device)
    return (frames[..., :3, :3] @ local.unsqueeze(-1)).squeeze(-1) + frames[..., :3, 3]


def sphere_radii(dtype=torch.float32, device=None, *, robot: Robot | SphereModel | str) -> torch.Tensor:
    """Radii [m] of the collision spheres, (P,)."""
    return torch.as_tensor(sphere_model(robot).radii, dtype=dtype, device=device)


def penetration(q: torch.Tensor, base: torch.Tensor, centre: torch.Tensor, rotation: torch.Tensor, half: torch.Tensor,
                mask: torch.Tensor, margin: float = 0.02, kind: torch.Tensor | None = None, *,
                robot: Robot | SphereModel | str) -> torch.Tensor:
    """The penalty per configuration, ``sum relu(r + margin - d)^2`` [m^2] over spheres and present obstacles, (B,).

    Shapes: q (B, 6) [rad], base (B, 3) [m]; obstacles as in :func:`obstacle_signed_distance` (``kind`` None:
    all boxes); mask (B, K) bool.
    """
    points = sphere_centres(q, base, robot=robot)
    distance = obstacle_signed_distance(points, centre, rotation, half, kind)  # (B, P, K)
    reach = sphere_radii(q.dtype, q.device, robot=robot)[None, :, None] + margin - distance
    return (reach.clamp(min=0.0) ** 2 * mask.unsqueeze(1).to(q.dtype)).sum(dim=(1, 2))


def human_penetration(q: torch.Tensor, base: torch.Tensor, joints: torch.Tensor, radii: torch.Tensor,
                      margin: float = 0.02, *, robot: Robot | SphereModel | str) -> torch.Tensor:
    """The penalty of the worker's arm, ``sum relu(r + r_arm + margin - d)^2`` [m^2] over spheres and arm capsules, (B,).

    Shapes: q (B, 6) [rad], base (B, 3) [m], joints (B, 4, 3) [m] (shoulder, elbow,
    wrist, hand tip), radii (3,) or (B, 3) [m] of upper arm, forearm, hand.
    """
    points = sphere_centres(q, base, robot=robot)
    distance = segment_distance(points, joints[:, :-1], joints[:, 1:])  # (B, P, 3)
    arm = radii.to(q)
    arm = arm.unsqueeze(-2) if arm.dim() == 2 else arm[None, None, :]  # (B, 1, 3) or (1, 1, 3)
    reach = sphere_radii(q.dtype, q.device, robot=robot)[None, :, None] + arm + margin - distance
    return (reach.clamp(min=0.0) ** 2).sum(dim=(1, 2))


def self_penetration(q: torch.Tensor, margin: float = 0.0, *, robot: Robot | SphereModel | str) -> torch.Tensor:
    """Self-collision penalty ``sum relu(r_i + r_j + margin - |c_i - c_j|)^2`` [m^2] over sphere pairs of
    links that are not parent and child (the pairs the checker tests), (B,). The spheres lie inside the
    capsules, so with ``margin`` 0 the penalty is positive only where the checker's capsules overlap."""
    return self_penetration_of(sphere_centres(q, robot=robot), margin, robot=robot)


def self_penetration_of(centres: torch.Tensor, margin: float = 0.0, *, robot: Robot | SphereModel | str) -> torch.Tensor:
    """:func:`self_penetration` from sphere centres (B, P, 3) [m] already computed (by
    :func:`sphere_centres`, any base), so one forward kinematics serves every term; (B,)."""
    spheres = sphere_model(robot)
    i, j = torch.as_tensor(spheres.pair_i), torch.as_tensor(spheres.pair_j)
    distance = (centres[:, i] - centres[:, j]).norm(dim=-1)
    radii = sphere_radii(centres.dtype, centres.device, robot=robot)
    margins = torch.as_tensor(spheres.pair_margins(margin), dtype=centres.dtype, device=centres.device)
    return ((radii[i] + radii[j] + margins - distance).clamp(min=0.0) ** 2).sum(dim=1)
