"""The fast backend: exact distances (numba) between the robot's URDF capsules, its base
cylinder, the workspace's boxes and the worker's arm capsules (:mod:`kgp.geometry`)."""

from __future__ import annotations

import math

import numpy as np

from kgp.backends.model import CollisionModel, collision_model
from kgp.geometry.base import box_base_penetration
from kgp.geometry.scene import Scene, pack_human
from kgp.geometry.urdf import read_urdf
from kgp.robot import Robot
from kgp.world.workspace import Workspace


def arm_segments(arm, joints) -> np.ndarray:
    """Capsule axes (3, 2, 3) [m] of the worker's arm at ``joints`` (4, 3), as :func:`kgp.human.set_arm_pose`
    places them: each capsule keeps its own length and is centred on its segment, along it."""
    joints = np.asarray(joints, dtype=float)
    out = np.empty((3, 2, 3))
    for i, length in enumerate(arm.lengths):
        a, b = joints[i], joints[i + 1]
        d = b - a
        n = math.sqrt(float(d @ d))
        direction = d / n if n > 0 else np.array([0.0, 0.0, 1.0])  # pybullet: identity, the capsule along +z
        centre = (a + b) / 2
        out[i, 0] = centre - direction * (length / 2)
        out[i, 1] = centre + direction * (length / 2)
    return out


class FastBackend:
    """The default backend; every state costs well under a microsecond. Its own :class:`~kgp.backends.Kernels`,
    and certified motion checks."""

    name = "fast"
    certified = True

    def __init__(self, workspace: Workspace, robot: Robot, model: CollisionModel | None = None) -> None:
        self.workspace = workspace
        model = collision_model(workspace, robot) if model is None else model
        self.model = read_urdf(model.urdf)
        self.scene = Scene(self.model, workspace.base, workspace.obstacles, allowed=model.allowed_indices(self.model.links))
        self._arm = workspace.human
        self._last: tuple = (None, None)  # (a read-only pose (4, 3), its packed capsules)

    def arm_capsules(self, joints: np.ndarray | None) -> np.ndarray | None:
        """The scene's ``human`` argument for the worker's arm at ``joints`` (4, 3) [m]: packed capsules
        (3, 13), or None for no arm. A read-only pose's capsules are kept until another pose comes:
        a moving arm is asked about at one pose many times in a row (a writable one may change, so
        it is packed every time)."""
        if joints is None:
            return None
        pose, packed = self._last
        if joints is not pose:
            packed = pack_human(arm_segments(self._arm, joints), self._arm.radii)
            if not joints.flags.writeable:
                self._last = (joints, packed)
        return packed

    def close(self) -> None:
        pass

    def base_depths(self) -> list[tuple[str, float]]:
        return [(box.name, box_base_penetration(box, self.workspace.base, self.model)) for box in self.workspace.obstacles]

    def free(self, qs: np.ndarray, pose: np.ndarray | None = None) -> np.ndarray:
        return self.scene.free(qs, self.arm_capsules(pose))

    def warm_up(self, limits: np.ndarray, resolution: float, certified: bool = False) -> None:
        self.scene.warm_up(limits, resolution, certified)

    def kernels(self) -> FastBackend:
        """This backend: it is its own compiled one-call checks (:class:`kgp.backends.Kernels`)."""
        return self

    def free_one(self, q: np.ndarray, limits: np.ndarray, pose: np.ndarray | None = None) -> int:
        return self.scene.free_one(q, limits, self.arm_capsules(pose))

    def free_within(self, qs: np.ndarray, limits: np.ndarray, pose: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        return self.scene.free_within(qs, limits, self.arm_capsules(pose))

    def motions_free(self, q0s, q1s, steps, orders, offsets, pose: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        return self.scene.motions_free(q0s, q1s, steps, orders, offsets, self.arm_capsules(pose))

    def motion_one(self, q0: np.ndarray, q1: np.ndarray, limits: np.ndarray, resolution: float,
                   pose: np.ndarray | None = None) -> int:
        return self.scene.motion_one(q0, q1, limits, resolution, self.arm_capsules(pose))

    def packed(self, pose: np.ndarray | None = None) -> tuple:
        """The scene's packed arrays with the arm at ``pose`` (4, 3) [m] or none: what the compiled kernels take
        after the configurations (:mod:`kgp.geometry.kernels`), for a kernel that checks states itself."""
        return self.scene._arrays(self.arm_capsules(pose))

    def levers(self) -> np.ndarray:
        """How far [m] any point of each capsule can move per unit of each joint value, (C, dof) (:meth:`Scene._levers`)."""
        if self.scene._lever_table is None:
            self.scene._lever_table = self.scene._levers()
        return self.scene._lever_table

    def motions_certified(self, q0s, q1s, pose: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        return self.scene.motions_certified(q0s, q1s, human=self.arm_capsules(pose))

    def contacts(self, q: np.ndarray, pose: np.ndarray | None = None) -> list[tuple[str, str, float]]:
        segments = ("upper_arm", "forearm", "hand")
        return [
            (c.link, f"human:{segments[int(c.other)]}" if c.kind == "human" else c.other, c.distance)
            for c in self.scene.contacts(np.asarray(q, dtype=float), human=self.arm_capsules(pose))
        ]
