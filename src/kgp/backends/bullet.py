"""The pybullet backend: one DIRECT client with the robot (capsules, self-collision except
parent/child), the workspace's boxes, cylinders and spheres and, where there is one, the worker's arm.

A state is free when ``getContactPoints`` after ``performCollisionDetection``
reports no point of signed distance <= 0. pybullet's boxes and cylinders are
rounded at their edges by a 1 mm collision margin (docs/collision.md), so at an
edge, a corner or a cylinder's rim it reports up to 0.73 mm more clearance than
the exact shape has; its spheres are exact.
"""

from __future__ import annotations

import numpy as np

from kgp.backends.model import CollisionModel, collision_model
from kgp.backends.quiet import import_pybullet, quiet
from kgp.errors import InputError
from kgp.robot import Robot
from kgp.world.workspace import Obstacle, Workspace


def _quaternion(rpy) -> tuple[float, float, float, float]:
    p = import_pybullet()
    return tuple(p.getQuaternionFromEuler(list(rpy)))


def add_obstacle(client: int, box: Obstacle, rgba=None) -> int:
    """Create a static body for the box, cylinder or sphere ``box`` in ``client``; with ``rgba`` it also gets a visual.

    pybullet's cylinder has its axis along its body's z, as :class:`kgp.world.workspace.Cylinder` has, and the
    full height ("height", "length" for a visual) along it.
    """
    p = import_pybullet()
    if box.shape == "cylinder":
        geometry, collision, visible = p.GEOM_CYLINDER, {"radius": box.radius, "height": box.length}, {"radius": box.radius, "length": box.length}
    elif box.shape == "sphere":
        geometry, collision, visible = p.GEOM_SPHERE, {"radius": box.radius}, {"radius": box.radius}
    else:
        half = [s / 2 for s in box.size]
        geometry, collision, visible = p.GEOM_BOX, {"halfExtents": half}, {"halfExtents": half}
    shape = p.createCollisionShape(geometry, **collision, physicsClientId=client)
    visual = -1
    if rgba is not None:
        visual = p.createVisualShape(geometry, **visible, rgbaColor=list(rgba), physicsClientId=client)
    return p.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=shape,
        baseVisualShapeIndex=visual,
        basePosition=list(box.center),
        baseOrientation=_quaternion(box.rpy),
        physicsClientId=client,
    )


#: The name kgp.collision and older callers import.
add_box = add_obstacle


def load_robot(client: int, robot: Robot, base, urdf=None) -> int:
    """Load the robot's URDF (or ``urdf``, its copy with a tool: :mod:`kgp.backends.model`) into ``client``:
    fixed base, self-collision except parent/child."""
    p = import_pybullet()
    flags = p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT
    with quiet(1):
        return p.loadURDF(
            str(robot.urdf_path if urdf is None else urdf), basePosition=list(base), useFixedBase=True, flags=flags,
            physicsClientId=client
        )


class PybulletBackend:
    """The reference backend; one pybullet query per configuration."""

    name = "pybullet"
    certified = False  # pybullet's contacts carry no exact distance to advance by

    def __init__(self, workspace: Workspace, robot: Robot, model: CollisionModel | None = None) -> None:
        self.workspace = workspace
        model = collision_model(workspace, robot) if model is None else model
        self._p = import_pybullet()
        self._client = self._p.connect(self._p.DIRECT)
        self._robot_id = load_robot(self._client, robot, workspace.base, model.urdf)
        self._box_ids = [add_obstacle(self._client, box) for box in workspace.obstacles]
        # pybullet numbers every URDF joint, fixed ones too: find the six by name
        info = [self._p.getJointInfo(self._robot_id, j, physicsClientId=self._client)
                for j in range(self._p.getNumJoints(self._robot_id, physicsClientId=self._client))]
        index = {row[1].decode(): row[0] for row in info}
        self._joints = [index[name] for name in robot.joint_names]
        self._link_names = {row[0]: row[12].decode() for row in info} | {-1: robot.link_names[0]}
        link_index = {name: index for index, name in self._link_names.items()}
        for a, b in model.allowed:  # pairs the workspace allows, the tool and the link it is bolted to
            self._p.setCollisionFilterPair(self._robot_id, self._robot_id, link_index[a], link_index[b], 0,
                                           physicsClientId=self._client)
        self._arm_ids: tuple[int, ...] = ()
        if workspace.human is not None:
            from kgp.human.bodies import add_arm  # only cells with a worker need it

            self._arm_ids = add_arm(self._client, workspace.human, joints=self._parked_arm())
        self._placed: np.ndarray | None = None  # the arm's pose now: parked (None) or a read-only (4, 3) pose
        for body in (*self._box_ids, *self._arm_ids):
            self._p.setCollisionFilterPair(self._robot_id, body, -1, -1, 0, physicsClientId=self._client)

    def _parked_arm(self) -> np.ndarray:
        """A pose of the arm far below the cell, where nothing can touch it."""
        arm = self.workspace.human
        return np.asarray(arm.shoulder) + np.array([0.0, 0.0, -100.0]) - np.outer([0.0, *np.cumsum(arm.lengths)], [0.0, 0.0, 1.0])

    def _place_arm(self, joints: np.ndarray | None) -> None:
        """Move the arm's bodies to ``joints`` (4, 3) [m] (None: parked) unless they are there already."""
        if not self._arm_ids or (joints is self._placed and (joints is None or not joints.flags.writeable)):
            return
        from kgp.human.bodies import set_arm_pose

        set_arm_pose(self._client, self._arm_ids, self._parked_arm() if joints is None else joints)
        self._placed = joints

    def close(self) -> None:
        if self._client is not None:
            try:
                self._p.disconnect(physicsClientId=self._client)
            except Exception:  # noqa: BLE001 - already gone at interpreter exit
                pass
            self._client = None

    def kernels(self) -> None:
        """None: no compiled one-call checks; the checker asks :meth:`free` and :meth:`motions_free`."""
        return None

    def warm_up(self, limits: np.ndarray, resolution: float, certified: bool = False) -> None:
        """Nothing to compile."""

    def motions_certified(self, q0s, q1s, pose: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        raise InputError("the pybullet checker offers no certified motion check; use --backend fast")

    def base_depths(self) -> list[tuple[str, float]]:
        out = []
        for box, body in zip(self.workspace.obstacles, self._box_ids):
            points = self._p.getClosestPoints(self._robot_id, body, distance=0.0, linkIndexA=-1, physicsClientId=self._client)
            out.append((box.name, -min((pt[8] for pt in points), default=0.0)))
        return out

    def _set(self, q: np.ndarray) -> None:
        self._p.resetJointStatesMultiDof(self._robot_id, self._joints, [[v] for v in q.tolist()], physicsClientId=self._client)

    def _free(self, q: np.ndarray) -> bool:
        self._set(q)
        self._p.performCollisionDetection(physicsClientId=self._client)
        for point in self._p.getContactPoints(bodyA=self._robot_id, physicsClientId=self._client):
            if point[8] <= 0.0:
                return False
        return True

    def free(self, qs: np.ndarray, pose: np.ndarray | None = None) -> np.ndarray:
        self._place_arm(pose)
        return np.fromiter((self._free(q) for q in qs), dtype=bool, count=len(qs))

    def motions_free(self, q0s, q1s, steps, orders, offsets, pose: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        self._place_arm(pose)
        ok = np.ones(len(q0s), dtype=bool)
        counts = np.zeros(len(q0s), dtype=np.int64)
        for m, (q0, q1, n) in enumerate(zip(q0s, q1s, steps)):
            t = np.linspace(0.0, 1.0, int(n) + 1)  # the states of kgp.collision.interpolate, bit for bit
            for index in orders[offsets[m]:offsets[m + 1]]:
                counts[m] += 1
                q = q1 if index == n else q0 + t[index] * (q1 - q0)
                if not self._free(q):
                    ok[m] = False
                    break
        return ok, counts

    def contacts(self, q: np.ndarray, pose: np.ndarray | None = None) -> list[tuple[str, str, float]]:
        self._place_arm(pose)
        self._set(np.asarray(q, dtype=float))
        self._p.performCollisionDetection(physicsClientId=self._client)
        names = {body: box.name for body, box in zip(self._box_ids, self.workspace.obstacles)}
        names.update({body: f"human:{segment}" for body, segment in zip(self._arm_ids, ("upper_arm", "forearm", "hand"))})
        out = []
        for point in self._p.getContactPoints(bodyA=self._robot_id, physicsClientId=self._client):
            if point[8] <= 0.0:
                other = self._link_names[point[4]] if point[2] == self._robot_id else names.get(point[2], "?")
                out.append((self._link_names[point[3]], other, float(point[8])))
        return out
