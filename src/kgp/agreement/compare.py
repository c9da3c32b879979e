"""Do the two backends agree? Compare them configuration by configuration and explain every difference.

Each configuration is checked by both backends. Where they differ, the fast
backend's exact clearance (the smallest signed distance of any tested pair)
says how far from a surface the configuration lies:

- ``surface``: within :data:`BAND` of an exact surface: the two answer the
  same geometric question and round differently at the contact itself.
- ``rounding``: explained by pybullet's 1 mm collision margin. pybullet's
  boxes are the exact boxes with their edges rounded by 1 mm (0.41 mm off at
  an edge, 0.73 mm at a corner), and its base cylinder is the URDF's swept by
  a 1 mm ball. A difference is of this class when the exact clearance is
  within the margin (+ the band) of 0 and the shapes as pybullet has them
  (``Scene(margin=PYBULLET_MARGIN)``) give pybullet's answer (or lie within
  the band): pybullet is right about its own shapes, the fast backend about
  the exact ones.
- ``history``: pybullet's answer depended on the state it checked before:
  a fresh pybullet client agrees with the fast backend. pybullet keeps
  contact points between queries (persistent manifolds) and refreshes rather
  than recomputes them, so a contact of the previous state can survive into
  the next one.
- ``outside``: anything else: a real disagreement.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kgp.geometry.scene import Scene

#: Half width [m] of the band around a surface inside which the backends may differ.
BAND = 1e-4
#: pybullet's collision margin [m]: its boxes and cylinders have edges rounded by this radius.
PYBULLET_MARGIN = 0.001


@dataclass(frozen=True)
class Difference:
    """One configuration the backends disagree on.

    Attributes:
        kind: ``surface``, ``rounding``, ``history`` or ``outside``.
        exact: the fast backend's clearance [m]; rounded: the same with pybullet's rounded edges [m].
        fast_free: the fast backend's answer (pybullet's is the opposite); q: the configuration [rad] (6,).
    """

    kind: str
    exact: float
    rounded: float
    fast_free: bool
    q: np.ndarray


@dataclass
class Agreement:
    """Counts of a comparison, and the configurations that differ.

    Attributes:
        configurations: how many were compared.
        fast_free, pybullet_free: how many each backend found free.
        surface, rounding, outside: differing configurations by class (see the module docstring).
        differences: a :class:`Difference` for each configuration where they differ.
    """

    configurations: int = 0
    fast_free: int = 0
    pybullet_free: int = 0
    surface: int = 0
    rounding: int = 0
    history: int = 0
    outside: int = 0
    differences: list = field(default_factory=list)

    @property
    def differing(self) -> int:
        return self.surface + self.rounding + self.history + self.outside

    def add(self, other: Agreement) -> None:
        for name in ("configurations", "fast_free", "pybullet_free", "surface", "rounding", "history", "outside"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.differences.extend(other.differences)


def classify(exact: float, rounded: float, pybullet_free: bool) -> str:
    """The class of a difference from the exact clearance, the clearance of pybullet's own shapes [m]
    and pybullet's answer."""
    if abs(exact) < BAND:
        return "surface"
    explained = rounded > -BAND if pybullet_free else rounded < BAND
    if abs(exact) <= PYBULLET_MARGIN + BAND and explained:
        return "rounding"
    return "outside"


def compare(fast, bullet, qs: np.ndarray) -> Agreement:
    """Check ``qs`` (B, 6) with two checkers of the same workspace (and arm pose): the fast one and pybullet's."""
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    a = fast.is_valid_batch(qs)
    b = bullet.is_valid_batch(qs)
    result = Agreement(configurations=len(qs), fast_free=int(a.sum()), pybullet_free=int(b.sum()))
    differing = np.flatnonzero(a != b)
    if len(differing):
        from kgp.collision import CollisionChecker  # the checker module imports this package

        backend = fast._backend  # the exact distances of the very scene checked
        exact_scene: Scene = backend.scene
        rounded = Scene(exact_scene.model, fast.workspace.base, fast.workspace.obstacles, margin=PYBULLET_MARGIN,
                        allowed=exact_scene.allowed)
        arm = backend.arm_capsules(fast.human_joints)  # the same arm pose in both scenes
        for i in differing:
            d_exact, d_rounded = exact_scene.clearance(qs[i], human=arm), rounded.clearance(qs[i], human=arm)
            with CollisionChecker(fast.workspace, backend="pybullet") as fresh:
                again = fresh.with_human(fast.human_joints).is_valid(qs[i])
            kind = "history" if again == bool(a[i]) else classify(d_exact, d_rounded, bool(b[i]))
            setattr(result, kind, getattr(result, kind) + 1)
            result.differences.append(Difference(kind, d_exact, d_rounded, bool(a[i]), qs[i].copy()))
    return result
