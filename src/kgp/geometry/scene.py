"""A robot among obstacles (and a worker's arm) as packed arrays, with batched exact checks.

:class:`Scene` is what the ``fast`` collision backend holds: the robot model
read from its URDF, the workspace's oriented boxes, cylinders and spheres, and the arm's capsules
where there is one. Its methods take configurations (B, dof) [rad] or
motions and return numpy arrays; the work happens in
:mod:`kgp.geometry.kernels`. Joint limits are the caller's business.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from kgp.geometry import advancement, kernels, motions
from kgp.geometry.urdf import RobotModel

#: Batches at least this large run on every numba thread, smaller ones on one: waking the other threads costs
#: from ~10 µs on an idle machine to milliseconds on a loaded one (docs/collision.md).
PARALLEL_BATCH = 1024
#: Configurations per task of the parallel kernel.
CHUNK = 64
#: Calls with fewer states than this run the plain loops (:func:`kgp.geometry.kernels.valid_serial`,
#: :func:`kgp.geometry.motions.motions_serial`); larger ones the parallel kernels, in the calling thread
#: alone below :data:`PARALLEL_BATCH` (see :func:`_alone`).
SMALL = 4
#: With more than one numba thread allowed, calls with fewer states than this run the plain loops too:
#: setting the count to 1 and back (~2.5 µs) costs more than the parallel kernel saves on them.
ALONE = 32
_JOINT_KINDS = {"fixed": 0, "revolute": 1, "continuous": 1, "prismatic": 2}


def _alone(threads: int, kernel, *args):
    """Run the parallel ``kernel`` on ``args`` in the calling thread alone (its result); ``threads``: numba's thread count now.

    Why a parallel kernel for serial work: numba compiles the body of a parallel
    loop (and what it calls) as a function whose array arguments it marks as not
    aliasing each other, and the same states cost ~15% less than through the
    plain loop (measured: 535 vs 648 ns per free state on ws01, and 2x on the
    capsule segments alone; docs/collision.md). With other threads allowed, the
    launch would wake them for nothing (~5 µs), so the count is set to 1 around
    the call (~2 µs) unless it is 1 already (a pool worker's).
    """
    if threads == 1:
        return kernel(*args)
    numba.set_num_threads(1)
    try:
        return kernel(*args)
    finally:
        numba.set_num_threads(threads)


@dataclass(frozen=True)
class Contact:
    """One tested pair and its signed distance [m] (<= 0: touching or overlapping).

    Attributes:
        kind: ``box``, ``cylinder``, ``sphere``, ``human``, ``self`` or ``base`` (a static shape of the root link).
        link: the robot link's name; other: the obstacle's name, the arm segment's index, or the other link's name.
    """

    kind: str
    link: str
    other: str
    distance: float


def pack_boxes(boxes: Sequence, shrink: float = 0.0) -> np.ndarray:
    """Boxes (:class:`kgp.world.workspace.Box`-like: center, size, rotation) -> (K, 22); ``shrink`` [m] comes off every half extent."""
    out = np.zeros((len(boxes), 22))
    for k, box in enumerate(boxes):
        half = np.asarray(box.size, dtype=float) / 2 - shrink
        rotation = np.asarray(box.rotation, dtype=float)
        out[k, 0:3] = box.center
        out[k, 3:12] = rotation.reshape(9)
        out[k, 12:15] = half
        out[k, 15] = float(np.linalg.norm(half))
        reach = np.abs(rotation) @ half  # the rotated box's bounding box
        out[k, 16:19] = out[k, 0:3] - reach
        out[k, 19:22] = out[k, 0:3] + reach
    return out


def _round_row(centre, axis, half_length, radius, kind) -> list[float]:
    """One row of the round-shape table (kernels' ``cylinders``): a cylinder (kind 0) or a ball (kind 1)."""
    centre, axis = np.asarray(centre, dtype=float), np.asarray(axis, dtype=float)
    if kind == kernels.BALL:
        reach, bound = np.full(3, radius), radius
    else:  # the bounding box of a cylinder: half length along the axis, radius across it
        reach = half_length * np.abs(axis) + radius * np.sqrt(np.clip(1.0 - axis**2, 0.0, None))
        bound = float(np.hypot(half_length, radius))
    return [*centre, *axis, half_length, radius, bound, *(centre - reach), *(centre + reach), kind]


def pack_round(obstacles: Sequence, shrink: float = 0.0) -> np.ndarray:
    """Cylinders and spheres (:class:`kgp.world.workspace.Cylinder`, :class:`~kgp.world.workspace.Sphere`) -> (N, 16) rows of the
    round-shape table; ``shrink`` [m] comes off a cylinder's radius and half length and a sphere's radius."""
    rows = []
    for obstacle in obstacles:
        if obstacle.shape == "sphere":
            rows.append(_round_row(obstacle.center, (0.0, 0.0, 0.0), 0.0, obstacle.radius - shrink, kernels.BALL))
        else:
            rows.append(_round_row(obstacle.center, obstacle.axis, obstacle.length / 2 - shrink, obstacle.radius - shrink, 0.0))
    return np.array(rows, dtype=float).reshape(-1, 16)


def pack_human(segments: np.ndarray | None, radii) -> np.ndarray:
    """Capsule segments (H, 2, 3) [m] and radii (H,) -> (H, 13), the ``human`` argument of
    :class:`Scene`'s checks; None: no arm, :data:`NO_HUMAN`."""
    if segments is None:
        return NO_HUMAN
    segments = np.asarray(segments, dtype=float).reshape(-1, 2, 3)
    return np.concatenate([segments.reshape(-1, 6), np.asarray(radii, dtype=float).reshape(-1, 1),
                           segments.min(axis=1), segments.max(axis=1)], axis=1)


#: The packed capsules of no arm at all, (0, 13). Not flagged read-only: numba would compile
#: every kernel a second time for a read-only argument.
NO_HUMAN = np.zeros((0, 13))


class Scene:
    """The robot ``model`` with its root at ``base`` among ``obstacles``.

    The worker's arm is not part of the scene: every check takes it as a value,
    ``human`` (packed capsules (H, 13) from :func:`pack_human`; None: no arm).

    Args:
        model: the robot's kinematics and collision shapes (:func:`kgp.geometry.urdf.read_urdf`).
        base: world position of the root link [m], (3,).
        obstacles: the workspace's boxes, cylinders and spheres (:mod:`kgp.world.workspace` values; anything with
            ``center``, ``size`` and ``rotation`` is a box), never dropped whatever their size.
        margin: pybullet's collision margin [m], to mimic its shapes: a box or a cylinder
            obstacle is shrunk by ``margin`` and swept by a ball of that radius (same faces,
            rounded edges), a sphere stays exact, the root's static cylinder is swept by the
            ball (1 mm larger all round for pybullet's 0.001 m). 0 (the default) gives the exact shapes;
            :mod:`kgp.agreement` uses pybullet's to explain where the two
            backends differ.
        allowed: pairs of link indices (each sorted) whose shapes are not tested against each other
            (a workspace's allowed collisions, a tool and the link it is bolted to).
    """

    def __init__(self, model: RobotModel, base, obstacles: Sequence = (), margin: float = 0.0,
                 allowed: frozenset = frozenset()) -> None:
        self.model = model
        self.margin = float(margin)
        self.allowed = frozenset(allowed)
        boxes = [o for o in obstacles if getattr(o, "shape", "box") == "box"]
        round_ = [o for o in obstacles if getattr(o, "shape", "box") != "box"]
        self.box_names = [getattr(box, "name", str(k)) for k, box in enumerate(boxes)]
        #: (kind, name) of each workspace cylinder or sphere, in the order of the round-shape table after the root's.
        self.round_names = [(o.shape, o.name) for o in round_]
        joints_int, joints = [], []
        dof = 0
        for joint in model.joints:
            index = -1
            if joint.kind != "fixed":
                index, dof = dof, dof + 1
            identity = int(np.array_equal(joint.rotation, np.eye(3)))
            joints_int.append([joint.parent, joint.child, _JOINT_KINDS[joint.kind], index, identity])
            joints.append(np.concatenate([joint.rotation.reshape(9), joint.translation, joint.axis]))
        self.dof = dof
        self._joints_int = np.asarray(joints_int, dtype=np.int64).reshape(-1, 5)
        self._joints = np.asarray(joints, dtype=float).reshape(-1, 15)
        # the collision kernels' chain: only the joints on the way to a link that carries a capsule (a
        # tool flange frame without shapes costs nothing); the order, parents first, is kept
        carried = {c.link for c in model.capsules}
        parent_of = {joint.child: joint.parent for joint in model.joints}
        for link in list(carried):
            while link in parent_of:
                link = parent_of[link]
                carried.add(link)
        kept = [k for k, joint in enumerate(model.joints) if joint.child in carried]
        self._chain_int, self._chain = self._joints_int[kept].copy(), self._joints[kept].copy()
        self._unbounded = np.array([[-np.inf] * dof, [np.inf] * dof])  # the limits of :meth:`free`: none
        self._base = np.concatenate([np.eye(3).reshape(9), np.asarray(base, dtype=float)])
        caps = model.capsules
        self._capsules = np.array(
            [[*c.p0, *c.p1, c.radius, np.linalg.norm(np.asarray(c.p1) - c.p0) / 2 + c.radius] for c in caps]
        ).reshape(-1, 8)
        self._capsule_link = np.array([c.link for c in caps], dtype=np.int64)
        self._moving = self._capsule_link != 0
        linked = set(model.self_pairs()) - self.allowed
        self._pairs = np.array(
            [(i, j) for i in range(len(caps)) for j in range(i + 1, len(caps))
             if tuple(sorted((caps[i].link, caps[j].link))) in linked], dtype=np.int64,
        ).reshape(-1, 2)
        # one table of round shapes: the root's cylinders (they never move: posed here once; paired with the capsules
        # their link may touch), then the workspace's cylinders and spheres (paired, like boxes, with every moving capsule)
        cylinders = [_round_row(np.asarray(base, dtype=float) + y.center, y.axis, y.half_length, y.radius, 0.0)
                     for y in model.cylinders]
        self._cylinders = np.concatenate([np.array(cylinders).reshape(-1, 16), pack_round(round_, shrink=margin)])
        own = len(model.cylinders)
        self._cylinder_pairs = np.array(
            [(k, c) for k, y in enumerate(model.cylinders) for c, capsule in enumerate(caps)
             if tuple(sorted((y.link, capsule.link))) in linked]
            + [(own + k, c) for k in range(len(round_)) for c in range(len(caps)) if self._moving[c]], dtype=np.int64,
        ).reshape(-1, 2)
        self._boxes = pack_boxes(boxes, shrink=margin)
        self._links = len(model.links)
        self._lever_table: np.ndarray | None = None

    def _levers(self) -> np.ndarray:
        """(C, dof): how far [m] any point of each capsule can move per unit of each joint value.

        A revolute joint turns a point at most its distance from the joint's axis per radian; that
        distance is at most the distance from the joint frame's origin, bounded along the chain by
        the lengths of the later joint offsets plus the capsule's reach in its link frame. A
        prismatic joint moves every point after it by the joint's travel.
        """
        model = self.model
        joint_of_child = {joint.child: k for k, joint in enumerate(model.joints)}
        levers = np.zeros((len(model.capsules), self.dof))
        for c, capsule in enumerate(model.capsules):
            reach = max(float(np.linalg.norm(capsule.p0)), float(np.linalg.norm(capsule.p1))) + capsule.radius
            link, chain = capsule.link, reach
            while link in joint_of_child:  # up the chain: joint k moves this link
                k = joint_of_child[link]
                joint = model.joints[k]
                index = self._joints_int[k, 3]
                if index >= 0:
                    levers[c, index] = 1.0 if joint.kind == "prismatic" else chain
                chain += float(np.linalg.norm(joint.translation))
                link = joint.parent
        return levers

    # -- checks ------------------------------------------------------------------------
    def _arrays(self, human: np.ndarray | None) -> tuple:
        return (self._chain_int, self._chain, self._base, self._capsules, self._capsule_link, self._moving, self._pairs,
                self._cylinders, self._cylinder_pairs, self._boxes, NO_HUMAN if human is None else human, self.margin,
                self._links)

    def free(self, qs: np.ndarray, human: np.ndarray | None = None) -> np.ndarray:
        """Whether each configuration of ``qs`` (B, dof) [rad] is collision-free (with the arm ``human``); (B,) bool.
        A configuration that is not finite is not free; limits are the caller's (see :meth:`free_within`)."""
        return self.free_within(qs, self._unbounded, human)[0]

    def free_within(self, qs: np.ndarray, limits: np.ndarray, human: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """Whether each configuration of ``qs`` (B, dof) [rad] is finite, within ``limits`` (2, dof) (lower, upper
        [rad], float64) and collision-free: ((B,) bool, how many were within the limits and so checked)."""
        if not (qs.dtype == np.float64 and qs.flags.c_contiguous and qs.ndim == 2):
            qs = np.ascontiguousarray(qs, dtype=float).reshape(-1, self.dof)
        out = np.empty(len(qs), dtype=np.bool_)
        if len(qs) < SMALL:
            return out, kernels.valid_serial(qs, limits, *self._arrays(human), out)
        threads = numba.get_num_threads()
        if len(qs) >= PARALLEL_BATCH and threads > 1:
            # small chunks handed out one at a time: a thread the OS puts aside (other processes on the
            # cores) holds up one chunk, not its static half of the batch
            with numba.parallel_chunksize(1):
                return out, kernels.valid_parallel(qs, limits, *self._arrays(human), out, max(threads, len(qs) // CHUNK))
        if threads > 1 and len(qs) < ALONE:
            return out, kernels.valid_serial(qs, limits, *self._arrays(human), out)
        return out, _alone(threads, kernels.valid_parallel, qs, limits, *self._arrays(human), out, 1)

    def free_one(self, q: np.ndarray, limits: np.ndarray, human: np.ndarray | None = None) -> int:
        """One configuration (dof,) float64 contiguous [rad]: 0 if not finite or outside ``limits`` (2, dof), 1 if
        collision-free, -1 if not (:func:`kgp.geometry.kernels.valid_one`)."""
        return kernels.valid_one(q, limits, *self._arrays(human))

    def motions_free(self, q0s: np.ndarray, q1s: np.ndarray, steps: np.ndarray, orders: np.ndarray,
                     offsets: np.ndarray, human: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Straight motions ``q0s[m] -> q1s[m]`` (M, dof), ``steps[m]`` steps each, states checked in the
        order ``orders[offsets[m]:offsets[m + 1]]`` (step indices 1..n; the three int64 arrays); returns
        (free (M,), states checked (M,))."""
        if not (q0s.dtype == np.float64 and q0s.flags.c_contiguous and q0s.ndim == 2):
            q0s = np.ascontiguousarray(q0s, dtype=float).reshape(-1, self.dof)
        if not (q1s.dtype == np.float64 and q1s.flags.c_contiguous and q1s.ndim == 2):
            q1s = np.ascontiguousarray(q1s, dtype=float).reshape(-1, self.dof)
        ok = np.empty(len(q0s), dtype=np.bool_)
        counts = np.empty(len(q0s), dtype=np.int64)
        if offsets[-1] < SMALL:
            motions.motions_serial(q0s, q1s, steps, orders, offsets, *self._arrays(human), ok, counts)
            return ok, counts
        threads = numba.get_num_threads()
        if len(q0s) >= 8 and offsets[-1] >= PARALLEL_BATCH and threads > 1:
            with numba.parallel_chunksize(1):
                motions.motions_parallel(q0s, q1s, steps, orders, offsets, *self._arrays(human), ok, counts)
        elif threads > 1 and offsets[-1] < ALONE:
            motions.motions_serial(q0s, q1s, steps, orders, offsets, *self._arrays(human), ok, counts)
        else:
            _alone(threads, motions.motions_parallel, q0s, q1s, steps, orders, offsets, *self._arrays(human), ok, counts)
        return ok, counts

    def motion_one(self, q0: np.ndarray, q1: np.ndarray, limits: np.ndarray, resolution: float,
                   human: np.ndarray | None = None) -> int:
        """One straight motion, ends (dof,) float64 contiguous [rad], as :func:`kgp.geometry.motions.motion_one`
        checks it (``limits`` (2, dof): lower, upper [rad]; ``resolution`` [rad]): 0 outside the limits, else the
        states checked, negative for a collision."""
        kernel = motions.motion_one_alone if _THREADS == 1 else motions.motion_one
        return kernel(q0, q1, limits, resolution, *self._arrays(human))

    def warm_up(self, limits: np.ndarray, resolution: float, certified: bool = False) -> None:
        """Call every kernel of the checks once, and the certified motions' with ``certified``: numba loads
        each from its disk cache at its first call, or compiles it (seconds, the first time after an
        install), and no timed query should pay for that."""
        mid = np.ascontiguousarray((np.clip(limits[0], -np.pi, np.pi) + np.clip(limits[1], -np.pi, np.pi)) / 2)
        qs = np.repeat(mid[None], 2 * SMALL, axis=0)
        qs[SMALL:] += resolution * 3  # motions of a few states
        arrays = self._arrays(None)
        out = np.empty(len(qs), dtype=np.bool_)
        kernels.valid_serial(qs, limits, *arrays, out)
        kernels.valid_parallel(qs, limits, *arrays, out, 1)
        kernels.valid_one(mid, limits, *arrays)
        for kernel in (motions.motion_one, motions.motion_one_alone):
            kernel(qs[0], qs[-1], limits, resolution, *arrays)
        steps = np.full(SMALL, 3, dtype=np.int64)
        orders = np.tile(motions.bisection_order(3), SMALL)
        offsets = np.arange(SMALL + 1, dtype=np.int64) * 3
        ok, counts = np.empty(SMALL, dtype=np.bool_), np.empty(SMALL, dtype=np.int64)
        for kernel in (motions.motions_serial, motions.motions_parallel):
            kernel(qs[:SMALL], qs[SMALL:], steps, orders, offsets, *arrays, ok, counts)
        if certified:
            self.motions_certified(qs[:1], qs[-1:])

    def motions_certified(self, q0s: np.ndarray, q1s: np.ndarray, floor: float = 1e-5,
                          max_states: int = 100_000, human: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Straight motions proved collision-free by conservative advancement (:func:`kgp.geometry.advancement.certified_motions`):
        (proved free (M,), states evaluated (M,)). ``floor`` [m]: a pair this close is not proved apart."""
        q0s = np.ascontiguousarray(q0s, dtype=float).reshape(-1, self.dof)
        q1s = np.ascontiguousarray(q1s, dtype=float).reshape(-1, self.dof)
        ok = np.empty(len(q0s), dtype=np.bool_)
        counts = np.empty(len(q0s), dtype=np.int64)
        if self._lever_table is None:
            self._lever_table = self._levers()
        advancement.certified_motions(q0s, q1s, self._lever_table, float(floor), int(max_states), self._chain_int, self._chain,
                                  self._base, self._capsules, self._capsule_link, self._moving, self._pairs, self._cylinders,
                                  self._cylinder_pairs, self._boxes, NO_HUMAN if human is None else human, self._links,
                                  ok, counts)
        return ok, counts

    def segments(self, q: np.ndarray) -> np.ndarray:
        """World segment ends of every capsule at ``q`` (dof,), (C, 2, 3) [m]."""
        ends = np.empty((len(self._capsules), 4, 3))
        kernels.capsule_segments(np.asarray(q, dtype=float).reshape(1, -1), 0, self._chain_int, self._chain, self._base, self._capsules,
                                 self._capsule_link, np.empty((self._links, 3, 3)), np.empty((self._links, 3)), ends)
        return ends[:, :2]

    def link_poses(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (L, 3, 3) and origins (L, 3) [m] of every link of the model at ``q`` (dof,),
        in model link order; the robot's own frames, as 4 x 4 transforms, are :meth:`kgp.robot.Robot.link_frames`."""
        rotations, translations = np.empty((self._links, 3, 3)), np.empty((self._links, 3))
        kernels.forward(np.asarray(q, dtype=float).reshape(1, -1), 0, self._joints_int, self._joints, self._base, rotations, translations)
        return rotations, translations

    def contacts(self, q: np.ndarray, within: float = 0.0, human: np.ndarray | None = None) -> list[Contact]:
        """Every tested pair at ``q`` (dof,) (with the arm ``human``) whose signed distance [m] is <= ``within``, closest first."""
        human = NO_HUMAN if human is None else human
        ends = np.empty((len(self._capsules), 4, 3))
        kernels.capsule_segments(np.asarray(q, dtype=float).reshape(1, -1), 0, self._chain_int, self._chain, self._base, self._capsules,
                                 self._capsule_link, np.empty((self._links, 3, 3)), np.empty((self._links, 3)), ends)
        caps, names = self.model.capsules, self.model.links
        to_boxes = np.empty((len(caps), len(self._boxes)))
        to_human = np.empty((len(caps), len(human)))
        self_pairs = np.empty(len(self._pairs))
        to_cylinders = np.empty(len(self._cylinder_pairs))
        kernels.signed_distances(ends, self._capsules, self._moving, self._pairs, self._cylinders, self._cylinder_pairs,
                                 self._boxes, human, self.margin, to_boxes, to_human, self_pairs, to_cylinders)
        out = []
        for c, k in zip(*np.nonzero(to_boxes <= within)):
            out.append(Contact("box", names[caps[c].link], self.box_names[k], float(to_boxes[c, k])))
        for c, k in zip(*np.nonzero(to_human <= within)):
            out.append(Contact("human", names[caps[c].link], str(k), float(to_human[c, k])))
        for p in np.flatnonzero(self_pairs <= within):
            c, d = self._pairs[p]
            out.append(Contact("self", names[caps[c].link], names[caps[d].link], float(self_pairs[p])))
        own = len(self.model.cylinders)
        for p in np.flatnonzero(to_cylinders <= within):
            y, c = self._cylinder_pairs[p]
            if y < own:
                out.append(Contact("base", names[caps[c].link], names[self.model.cylinders[y].link], float(to_cylinders[p])))
            else:
                kind, name = self.round_names[y - own]
                out.append(Contact(kind, names[caps[c].link], name, float(to_cylinders[p])))
        return sorted(out, key=lambda contact: contact.distance)

    def clearance(self, q: np.ndarray, human: np.ndarray | None = None) -> float:
        """The smallest signed distance [m] of any tested pair at ``q`` (dof,) (with the arm ``human``); +inf with nothing to test."""
        found = self.contacts(q, within=np.inf, human=human)
        return found[0].distance if found else float("inf")


def set_threads(count: int) -> None:
    """Threads of the batched kernels in this process: 1 in each worker of a process pool, whose
    workers already fill the cores (more would only make them wait for each other).

    The count is also kept here, so that :meth:`Scene.motion_one` (OMPL's one motion per call, where
    asking numba costs a tenth of a short motion) knows it may run the faster one-task parallel kernel
    without waking other threads. Set numba's count behind this function's back and that choice may be
    stale: the answers stay the same, only slower (other threads woken for one task)."""
    global _THREADS
    _THREADS = max(1, min(int(count), numba.config.NUMBA_NUM_THREADS))
    numba.set_num_threads(_THREADS)


#: The thread count :func:`set_threads` last set in this process (None: never called, numba's own).
_THREADS: int | None = None
