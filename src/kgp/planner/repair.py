"""Repair of infeasible predictions inside the neural planners: projection, then shortening.

Algorithm 1 of the paper ends a query at the first prediction that collides.
The shipped network's failures are mostly near misses: a state a centimetre
or two inside a box, a self-collision, or a motion that clips a corner
(docs/results.md). :func:`repair` turns many of them into progress:

1. **Projection.** The infeasible state is pushed out of collision along the gradient of a differentiable
   penetration (:mod:`kgp.learning.clearance`'s spheres of the checker's robot: ``relu(r + margin - d)^2`` against the
   obstacles (boxes, cylinders, spheres: exact signed distances) and the worker's arm, plus the self-penetration
   of link pairs the checker tests), at most ``steps`` normalised steps of ``step_rad`` on the largest joint,
   clamped to the joint limits; the gradient in closed form in one numba kernel (:func:`_penalty_kernel`).
2. **Shortening.** If the projected state, or the motion to it from the frontier, is still infeasible, the
   step is cut to a half, then a quarter of the prediction (measured from the frontier) and projected again.

The gradient only proposes: every state and motion accepted here is checked by
the :class:`~kgp.collision.CollisionChecker`, and every returned path is
re-validated end to end by :func:`kgp.contract.result.settle`. A query may repair
at most :attr:`kgp.planner.kg.KGOptions.repair_budget` planning steps: after a repair the network often steers
straight back into the same box, and without a cap those queries spend the
whole time limit projecting again and again (docs/results.md measures it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from numba import njit

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.learning.clearance import self_penetration_of, sphere_centres, sphere_model, sphere_radii
from kgp.learning.distances import CYLINDER, SPHERE, obstacle_arrays, obstacle_signed_distance, segment_distance


@dataclass(frozen=True)
class RepairOptions:
    """Settings of :func:`repair`.

    Attributes:
        steps: gradient steps per projection.
        step_rad: the largest joint change of one gradient step [rad].
        margin_m: clearance the projection aims for against boxes and the worker's arm [m];
            it covers the spheres' shortfall inside the checker's capsules (<= 1.9 mm).
        self_margin_m: the same between the robot's own links [m].
        fractions: step lengths tried, as fractions of the predicted step from the frontier.
        gauss_newton: take the Gauss-Newton step to zero penetration where it is shorter
            than ``step_rad`` (fewer steps than fixed normalised steps).
    """

    steps: int = 12
    step_rad: float = 0.05
    margin_m: float = 0.01
    self_margin_m: float = 0.005
    fractions: tuple[float, ...] = (1.0, 0.5, 0.25)
    gauss_newton: bool = True

    def __post_init__(self) -> None:
        if self.steps < 1 or not self.step_rad > 0:
            raise InputError(f"repair needs steps >= 1 and step_rad > 0, got {self.steps} and {self.step_rad}")
        if self.margin_m < 0 or self.self_margin_m < 0:
            raise InputError("repair margins must be >= 0 m")
        if not self.fractions or not all(0 < f <= 1 for f in self.fractions):
            raise InputError(f"repair fractions must lie in (0, 1], got {self.fractions}")


class Projector:
    """The differentiable penetration of one checker's scene, and the projection along its gradient.

    Built once per workspace (``checker`` gives the workspace, the robot and its limits); the
    worker's arm is an argument of every call, its ``pose`` (joints (4, 3) [m], or None: no arm),
    since the dynamic simulation moves it between queries.

    Raises:
        InputError: the robot has a box or a cylinder on a moving link, which the spheres do not
            cover (:func:`kgp.learning.clearance.sphere_model`; one line).
    """

    def __init__(self, checker: CollisionChecker, options: RepairOptions) -> None:
        self.workspace = checker.workspace
        self.robot = checker.robot
        self.options = options
        self.spheres = sphere_model(checker.robot, checker.workspace.tool)  # the tool's spheres too
        self._pair_margins = np.ascontiguousarray(self.spheres.pair_margins(options.self_margin_m))
        base, centre, rotation, half, mask, kind = obstacle_arrays([checker.workspace])
        as64 = lambda a: torch.as_tensor(a, dtype=torch.float64)  # noqa: E731 - a one-line cast, named for the line below
        self._base, self._centre, self._rotation, self._half = as64(base), as64(centre), as64(rotation), as64(half)
        self._mask = torch.as_tensor(mask)
        self._kind = torch.as_tensor(kind)
        self._radii = sphere_radii(torch.float64, robot=self.spheres)
        arm = checker.workspace.human
        self._arm_radii = None if arm is None else as64(arm.radii)
        self._np_root = np.ascontiguousarray(self.spheres.root_frame(checker.workspace.base))
        self._np_centre, self._np_rotation, self._np_half, self._np_kind = (
            np.ascontiguousarray(a[0][mask[0]]) for a in (centre, rotation, half, kind))
        self._np_arm_radii = None if arm is None else np.asarray(arm.radii, dtype=float)
        self.lower = checker.robot.lower_array
        self.upper = checker.robot.upper_array

    def penalty(self, q: torch.Tensor, pose: np.ndarray | None = None) -> torch.Tensor:
        """``sum relu(r + margin - d)^2`` [m^2] over spheres x (boxes, the arm's capsules), plus
        the self-penetration with its margin; q (B, 6) [rad] float64 -> (B,)."""
        batch = q.shape[0]
        centres = sphere_centres(q, self._base.expand(batch, 3), robot=self.spheres)
        total = self_penetration_of(centres, self.options.self_margin_m, robot=self.spheres)
        reach_base = self._radii[None, :, None] + self.options.margin_m
        if self._mask.any():
            distance = obstacle_signed_distance(centres, self._centre.expand(batch, -1, -1), self._rotation.expand(batch, -1, -1, -1),
                                                self._half.expand(batch, -1, -1), self._kind.expand(batch, -1))
            total = total + ((reach_base - distance).clamp(min=0.0) ** 2).sum(dim=(1, 2))
        if pose is not None and self._arm_radii is not None:
            axis = torch.as_tensor(np.asarray(pose), dtype=torch.float64).expand(batch, -1, -1)
            distance = segment_distance(centres, axis[:, :-1], axis[:, 1:])
            total = total + ((reach_base + self._arm_radii[None, None, :] - distance).clamp(min=0.0) ** 2).sum(dim=(1, 2))
        return total

    def penalty_and_gradient(self, q: np.ndarray, pose: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`penalty` (B,) [m^2] and its gradient (B, 6) [m^2/rad] in closed form (numba).

        The projection runs a few of these per candidate on batches of 1-6 configurations,
        where torch's autograd costs ~1.5 ms a call in small-op overhead and numpy ~0.4 ms;
        the compiled loop costs a few microseconds. Tested equal to autograd of :meth:`penalty`.
        """
        q = np.ascontiguousarray(np.atleast_2d(np.asarray(q, dtype=float)))
        return _penalty_kernel(q, *self.kernel_arguments(pose))

    def kernel_arguments(self, pose: np.ndarray | None = None) -> tuple:
        """What :func:`_penalty_kernel` takes after the configurations, the worker's arm at ``pose`` (or none)."""
        if pose is not None and self._np_arm_radii is not None:
            joints = np.asarray(pose, dtype=float)
            arm_a, arm_axis, arm_radii = joints[:-1].copy(), np.diff(joints, axis=0), self._np_arm_radii
        else:
            arm_a, arm_axis, arm_radii = np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)
        spheres = self.spheres
        return (self._np_root, spheres.fixed, spheres.links, spheres.centres, spheres.radii, self._np_centre, self._np_rotation,
                self._np_half, self._np_kind, self.options.margin_m, spheres.pair_i, spheres.pair_j, self._pair_margins, arm_a,
                arm_axis, arm_radii)

    def project(self, qs: np.ndarray, pose: np.ndarray | None = None) -> np.ndarray:
        """Configurations (B, 6) [rad] moved down the penalty's gradient until it is 0 (or ``steps`` ran out).

        The rows are first clamped to the joint limits. Each step moves the largest joint by
        ``step_rad`` (the gradient normalised by its largest component), or takes the shorter
        Gauss-Newton step; rows at penalty 0 stay where they are. Returns (B, 6).
        """
        # the network also predicts past the joint limits ([-pi, pi]: a joint cannot wrap round)
        q = np.clip(np.asarray(qs, dtype=float).reshape(-1, 6), self.lower, self.upper)
        active = np.arange(len(q))
        for _ in range(self.options.steps):
            value, grad = self.penalty_and_gradient(q[active], pose)
            hot = value > 0
            if not hot.any():
                break
            grad, value = grad[hot], value[hot]
            largest = np.maximum(np.abs(grad).max(axis=1, keepdims=True), 1e-300)
            step = self.options.step_rad * grad / largest
            if self.options.gauss_newton:
                # the penalty is the square of a penetration depth: 2 L grad L / |grad L|^2 is the
                # step that takes the linearised depth to 0 (with 10% to spare), often one step
                newton = (2.2 * value / np.maximum((grad * grad).sum(axis=1), 1e-300))[:, None] * grad
                step = np.where(np.abs(newton).max(axis=1, keepdims=True) < self.options.step_rad, newton, step)
            rows = active[hot]
            q[rows] = np.clip(q[rows] - step, self.lower, self.upper)
            active = rows
        return q


def repair(checker: CollisionChecker, projector: Projector, frontiers: np.ndarray, proposals: np.ndarray,
           feasible: np.ndarray, backward: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Feasible replacements for the infeasible rows of ``proposals``.

    Args:
        frontiers: the branches' current states (B, 6) [rad], valid.
        proposals: the network's predictions from them (B, 6) [rad].
        feasible: (B,) bool, which proposals (state and motion from the frontier) the checker
            already accepted; those rows are returned unchanged.
        backward: (B,) bool, rows whose motion is checked from the new state to the frontier
            (a backward branch, traversed that way in the stitched path); default none.

    Returns:
        (states (B, 6), ok (B,) bool): for each row a state whose validity and motion from
        its frontier the checker confirmed (``ok``), or the original proposal (not ok).
        Each fraction of :attr:`RepairOptions.fractions` costs one batched projection over
        the rows still failing.
    """
    states = np.array(proposals, dtype=float, copy=True)
    ok = np.asarray(feasible, dtype=bool).copy()
    for fraction in projector.options.fractions:
        todo = np.flatnonzero(~ok)
        if not len(todo):
            break
        candidates = frontiers[todo] + fraction * (proposals[todo] - frontiers[todo])
        moved = projector.project(candidates, checker.human_joints)  # the arm where this checker sees it
        for row, before, after in zip(todo, candidates, moved):
            if fraction == 1.0 and np.array_equal(before, after):
                continue  # the checker has already refused this very state or motion
            if not checker.is_valid(after):
                continue
            reverse = backward is not None and backward[row]
            if checker.is_motion_valid(after, frontiers[row]) if reverse else checker.is_motion_valid(frontiers[row], after):
                states[row], ok[row] = after, True
    return states, ok


@njit(cache=True)
def _frames(q, root, fixed, frames, current) -> None:
    """Forward kinematics of one configuration q (6,) into ``frames`` (8, 4, 4): the frames of
    :class:`kgp.learning.clearance.SphereModel` from frame 0, ``root`` (4, 4) (for the UR robots
    :func:`kgp.robot.link_frames`); ``current`` (4, 4) is scratch.

    Products by hand: numba lowers ``@`` to BLAS, which needs scipy (not a kgp dependency)."""
    frames[0, :, :] = root
    current[:, :] = root
    for i in range(6):
        c, s = np.cos(q[i]), np.sin(q[i])
        turned = frames[i + 1]
        for r in range(4):  # current @ Rz(q_i): only the first two columns mix
            turned[r, 0] = current[r, 0] * c + current[r, 1] * s
            turned[r, 1] = current[r, 1] * c - current[r, 0] * s
            turned[r, 2] = current[r, 2]
            turned[r, 3] = current[r, 3]
        for r in range(4):  # current = turned @ fixed[i]
            for k in range(4):
                current[r, k] = (turned[r, 0] * fixed[i, 0, k] + turned[r, 1] * fixed[i, 1, k]
                                 + turned[r, 2] * fixed[i, 2, k] + turned[r, 3] * fixed[i, 3, k])
    frames[7, :, :] = current


@njit(cache=True)
def _distance(lx, kind, half) -> float:
    """Signed distance [m] of the local point ``lx`` (3,) to one obstacle (``kind``, ``half`` as
    :func:`kgp.learning.distances.obstacle_arrays` gives them)."""
    if kind == SPHERE:
        return np.sqrt(lx[0] * lx[0] + lx[1] * lx[1] + lx[2] * lx[2]) - half[0]
    if kind == CYLINDER:
        radial, axial = np.sqrt(lx[0] * lx[0] + lx[1] * lx[1]) - half[0], abs(lx[2]) - half[2]
        if radial > 0 or axial > 0:
            er, ez = max(radial, 0.0), max(axial, 0.0)
            return np.sqrt(er * er + ez * ez)
        return max(radial, axial)
    out_sq, worst = 0.0, -1e300
    for a in range(3):
        excess = abs(lx[a]) - half[a]
        if excess > 0:
            out_sq += excess * excess
        if excess > worst:
            worst = excess
    return np.sqrt(out_sq) + min(worst, 0.0)


@njit(cache=True)
def _direction(lx, kind, half, d_local) -> None:
    """The gradient of :func:`_distance` at ``lx`` into ``d_local`` (3,), in the obstacle's frame: the
    unit vector from the closest surface point (outside) or towards the nearest face (inside)."""
    d_local[:] = 0.0
    if kind == SPHERE:
        norm = np.sqrt(lx[0] * lx[0] + lx[1] * lx[1] + lx[2] * lx[2])
        if norm > 0:
            for a in range(3):
                d_local[a] = lx[a] / norm
        return
    if kind == CYLINDER:
        rho = np.sqrt(lx[0] * lx[0] + lx[1] * lx[1])
        radial, axial = rho - half[0], abs(lx[2]) - half[2]
        if radial > 0 or axial > 0:
            er, ez = max(radial, 0.0), max(axial, 0.0)
        else:
            er, ez = (1.0, 0.0) if radial > axial else (0.0, 1.0)
        scale = max(np.sqrt(er * er + ez * ez), 1e-300)
        if rho > 0:
            d_local[0], d_local[1] = er / scale * lx[0] / rho, er / scale * lx[1] / rho
        d_local[2] = ez / scale if lx[2] >= 0 else -ez / scale
        return
    out_sq, worst, axis = 0.0, -1e300, 0
    excess = np.empty(3)
    for a in range(3):
        excess[a] = abs(lx[a]) - half[a]
        if excess[a] > 0:
            out_sq += excess[a] * excess[a]
        if excess[a] > worst:
            worst, axis = excess[a], a
    out_norm = np.sqrt(out_sq)
    if out_norm > 0:
        for a in range(3):
            if excess[a] > 0:
                d_local[a] = excess[a] / out_norm
    else:
        d_local[axis] = 1.0
    for a in range(3):
        if lx[a] < 0:
            d_local[a] = -d_local[a]


@njit(cache=True)
def _obstacle_terms(value, p, radii, box_centre, box_rotation, box_half, box_kind, margin, grad_p) -> float:
    """``value`` plus every sphere's penetration of every obstacle (with ``margin``); adds dL/dp to ``grad_p``."""
    lx = np.empty(3)
    d_local = np.empty(3)
    for k in range(p.shape[0]):
        for m in range(box_centre.shape[0]):
            for a in range(3):
                lx[a] = ((p[k, 0] - box_centre[m, 0]) * box_rotation[m, 0, a] + (p[k, 1] - box_centre[m, 1]) * box_rotation[m, 1, a]
                         + (p[k, 2] - box_centre[m, 2]) * box_rotation[m, 2, a])
            reach = radii[k] + margin - _distance(lx, box_kind[m], box_half[m])
            if reach <= 0:
                continue
            value += reach * reach
            _direction(lx, box_kind[m], box_half[m], d_local)
            for a in range(3):
                world = box_rotation[m, a, 0] * d_local[0] + box_rotation[m, a, 1] * d_local[1] + box_rotation[m, a, 2] * d_local[2]
                grad_p[k, a] += -2.0 * reach * world
    return value


@njit(cache=True)
def _self_terms(value, p, radii, pair_i, pair_j, self_margin, grad_p) -> float:
    """``value`` plus the self-penetration of the checked sphere pairs, each with its ``self_margin`` (S,)
    (:meth:`kgp.learning.clearance.SphereModel.pair_margins`); adds dL/dp to ``grad_p``."""
    for n in range(pair_i.shape[0]):
        i, j = pair_i[n], pair_j[n]
        dx, dy, dz = p[i, 0] - p[j, 0], p[i, 1] - p[j, 1], p[i, 2] - p[j, 2]
        distance = np.sqrt(dx * dx + dy * dy + dz * dz)
        reach = radii[i] + radii[j] + self_margin[n] - distance
        if reach <= 0:
            continue
        value += reach * reach
        scale = -2.0 * reach / max(distance, 1e-12)
        grad_p[i, 0] += scale * dx
        grad_p[i, 1] += scale * dy
        grad_p[i, 2] += scale * dz
        grad_p[j, 0] -= scale * dx
        grad_p[j, 1] -= scale * dy
        grad_p[j, 2] -= scale * dz
    return value


@njit(cache=True)
def _arm_terms(value, p, radii, arm_a, arm_axis, arm_radii, margin, grad_p) -> float:
    """``value`` plus every sphere's penetration of the worker's arm capsules; adds dL/dp to ``grad_p``."""
    for k in range(p.shape[0]):
        for m in range(arm_a.shape[0]):
            ox, oy, oz = p[k, 0] - arm_a[m, 0], p[k, 1] - arm_a[m, 1], p[k, 2] - arm_a[m, 2]
            ax, ay, az = arm_axis[m, 0], arm_axis[m, 1], arm_axis[m, 2]
            t = min(max((ox * ax + oy * ay + oz * az) / max(ax * ax + ay * ay + az * az, 1e-12), 0.0), 1.0)
            wx, wy, wz = ox - t * ax, oy - t * ay, oz - t * az
            distance = np.sqrt(wx * wx + wy * wy + wz * wz)
            reach = radii[k] + arm_radii[m] + margin - distance
            if reach <= 0:
                continue
            value += reach * reach
            scale = -2.0 * reach / max(distance, 1e-12)
            grad_p[k, 0] += scale * wx
            grad_p[k, 1] += scale * wy
            grad_p[k, 2] += scale * wz
    return value


@njit(cache=True)
def _penalty_kernel(q, root, fixed, links, local, radii, box_centre, box_rotation, box_half, box_kind, margin, pair_i, pair_j,
                    self_margin, arm_a, arm_axis, arm_radii):
    """:meth:`Projector.penalty` and its gradient for configurations q (B, 6) [rad]; ((B,), (B, 6)).

    Forward kinematics by :func:`_frames` from frame 0 ``root`` (4, 4) (:meth:`kgp.learning.clearance.SphereModel.root_frame`);
    each sphere centre p gets dL/dp,
    and a revolute joint j (axis z_j through o_j) moves it by z_j x (p - o_j), so
    dL/dq_j = z_j . sum (p - o_j) x dL/dp over the spheres on links after joint j.
    ``box_kind`` (M,): each obstacle's shape (kgp.learning.distances' BOX, CYLINDER, SPHERE; ``box_half`` as
    :func:`kgp.learning.distances.obstacle_arrays` gives it); ``self_margin`` (S,) per sphere pair.
    """
    batch, spheres = q.shape[0], links.shape[0]
    total = np.zeros(batch)
    gradient = np.zeros((batch, 6))
    frames = np.empty((8, 4, 4))
    p = np.empty((spheres, 3))
    grad_p = np.empty((spheres, 3))
    scratch = np.empty((4, 4))
    for b in range(batch):
        _frames(q[b], root, fixed, frames, scratch)
        for k in range(spheres):
            f = frames[links[k]]
            for a in range(3):
                p[k, a] = f[a, 0] * local[k, 0] + f[a, 1] * local[k, 1] + f[a, 2] * local[k, 2] + f[a, 3]
        grad_p[:, :] = 0.0
        value = _obstacle_terms(0.0, p, radii, box_centre, box_rotation, box_half, box_kind, margin, grad_p)
        value = _self_terms(value, p, radii, pair_i, pair_j, self_margin, grad_p)
        value = _arm_terms(value, p, radii, arm_a, arm_axis, arm_radii, margin, grad_p)
        total[b] = value
        if value == 0.0:
            continue
        for j in range(6):
            f = frames[j + 1]  # joint j turns link j + 1 about its z axis
            for k in range(spheres):
                if links[k] <= j:
                    continue
                rx, ry, rzz = p[k, 0] - f[0, 3], p[k, 1] - f[1, 3], p[k, 2] - f[2, 3]
                gx, gy, gz = grad_p[k, 0], grad_p[k, 1], grad_p[k, 2]
                gradient[b, j] += f[0, 2] * (ry * gz - rzz * gy) + f[1, 2] * (rzz * gx - rx * gz) + f[2, 2] * (rx * gy - ry * gx)
    return total, gradient
