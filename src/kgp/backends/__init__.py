"""The collision backends behind :class:`kgp.collision.CollisionChecker`, and the one seam they share.

- ``fast`` (:class:`~kgp.backends.fast.FastBackend`): exact capsule/cylinder/box
  distances in numba (:mod:`kgp.geometry`), batched over configurations and motions;
  compiled one-call kernels, certified motion checks.
- ``pybullet`` (:class:`~kgp.backends.bullet.PybulletBackend`): one pybullet DIRECT
  client, the reference the fast backend is checked against.

Every backend answers the questions of :class:`Backend` on configurations already within the joint
limits; the checker does the rest (limits, interpolation, the ``checks`` counter). What a backend
offers beyond them it declares: :attr:`Backend.certified` (conservative-advancement motion checks)
and :meth:`Backend.kernels` (compiled one-call checks, :class:`Kernels`, or None). The checker reads
those declarations and nothing else of a backend, so a third backend is one class and one line of
:data:`REGISTRY`. The worker's arm is an argument of every question, ``pose``: its joints (4, 3) [m]
at that instant, or None for no arm; a backend keeps nothing of it between questions that a caller
could see (at most the last pose's shapes, to reuse).
"""

from __future__ import annotations

from importlib import import_module
from typing import Protocol

import numpy as np

from kgp.errors import InputError

#: Every backend: name -> (module, class, what ``--backend``'s help says of it), the default first. The module
#: is imported when the backend is first asked for (numba loads only then); the class declares what it offers.
REGISTRY: dict[str, tuple[str, str, str]] = {
    "fast": ("kgp.backends.fast", "FastBackend", "exact distances, numba"),
    "pybullet": ("kgp.backends.bullet", "PybulletBackend", "the reference"),
}
#: Backend names, the default first.
BACKENDS = tuple(REGISTRY)
DEFAULT_BACKEND = BACKENDS[0]


class Kernels(Protocol):
    """A backend's compiled one-call checks (limits and step counts inside them: OMPL asks about one state
    or motion per call, and checks made in Python cost as much as a short motion's states)."""

    def free_one(self, q: np.ndarray, limits: np.ndarray, pose: np.ndarray | None = None) -> int:
        """``q`` (dof,) within ``limits`` (2, dof) and free: 1; in collision: -1; outside the limits: 0."""

    def free_within(self, qs: np.ndarray, limits: np.ndarray, pose: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """(within the limits and free (B,), states checked) of configurations (B, dof)."""

    def motion_one(self, q0: np.ndarray, q1: np.ndarray, limits: np.ndarray, resolution: float,
                   pose: np.ndarray | None = None) -> int:
        """The sampled straight motion: states checked, positive if free, negative if not (0: an end outside)."""

    def packed(self, pose: np.ndarray | None = None) -> tuple:
        """The packed scene the kernels take after the configurations, the arm at ``pose``."""

    def levers(self) -> np.ndarray:
        """How far [m] any point of each capsule can move per radian of each joint, (C, dof)."""


class Backend(Protocol):
    """What a collision backend answers (configurations (B, dof) [rad], already within the limits), and what it
    offers beyond that (:attr:`certified`, :meth:`kernels`)."""

    name: str
    #: Whether :meth:`motions_certified` answers (conservative advancement on exact distances).
    certified: bool

    def free(self, qs: np.ndarray, pose: np.ndarray | None = None) -> np.ndarray:
        """Whether each configuration is collision-free (with the worker's arm at ``pose``); (B,) bool."""

    def motions_free(self, q0s: np.ndarray, q1s: np.ndarray, steps: np.ndarray, orders: np.ndarray,
                     offsets: np.ndarray, pose: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Straight motions checked in the given step order up to the first collision: (free (M,), states checked (M,))."""

    def motions_certified(self, q0s: np.ndarray, q1s: np.ndarray, pose: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Straight motions proved free or not: (free (M,), distance queries (M,)); only where :attr:`certified`."""

    def contacts(self, q: np.ndarray, pose: np.ndarray | None = None) -> list[tuple[str, str, float]]:
        """(robot link, other link or obstacle, signed distance [m]) of every contact (<= 0) at ``q``."""

    def base_depths(self) -> list[tuple[str, float]]:
        """(box name, how deep it cuts into the robot's base [m]) for every box."""

    def kernels(self) -> Kernels | None:
        """The compiled one-call checks, or None where the backend has none (the checker then asks :meth:`free`)."""

    def warm_up(self, limits: np.ndarray, resolution: float, certified: bool = False) -> None:
        """Load whatever the backend compiles before a timed query needs it (nothing, for most)."""

    def close(self) -> None:
        """Release what the backend holds."""


def check_backend(name: str) -> str:
    """``name`` if it is a backend, else InputError naming the allowed ones."""
    if name not in REGISTRY:
        raise InputError(f"unknown collision checker backend {name!r}; allowed: {', '.join(REGISTRY)}")
    return name


def backend_class(name: str) -> type:
    """The class of the backend called ``name`` (its module imported now); InputError names the allowed ones."""
    module, cls, _ = REGISTRY[check_backend(name)]
    return getattr(import_module(module), cls)


def backend_help() -> str:
    """The backends as ``--backend``'s help lists them: ``fast (exact distances, numba) or pybullet (the reference)``
    (no backend module imported)."""
    named = [f"{name} ({summary})" for name, (_, _, summary) in REGISTRY.items()]
    return ", ".join(named[:-1]) + " or " + named[-1] if len(named) > 1 else named[0]


def certified_backends() -> tuple[str, ...]:
    """The backends that offer certified motion checks (each backend's module is imported)."""
    return tuple(name for name in REGISTRY if backend_class(name).certified)


def make_backend(name: str, workspace, robot) -> Backend:
    """The backend called ``name`` for ``workspace`` (its robot with the workspace's tool and allowed collisions,
    :func:`kgp.backends.model.collision_model`); InputError names the allowed ones."""
    cls = backend_class(name)
    from kgp.backends.model import collision_model

    return cls(workspace, robot, collision_model(workspace, robot))
