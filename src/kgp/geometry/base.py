"""How deep an obstacle (box, cylinder, sphere) cuts into the robot's static base shapes: the check made once,
when a checker is built.

For two convex bodies A and B the penetration depth is the smallest
translation that separates them, ``min over unit n of h_A(n) + h_B(-n)``
(``h`` the support function); when that minimum is negative they are apart.
The minimum is searched on a dense set of directions (the box's face normals,
the cylinders' axes and a Fibonacci sphere) and refined locally around the
best ones, which gives the depth to a few micrometres: the check only has to
tell an obstacle resting on the base (0) from one cutting more than 1 mm into it.
"""

from __future__ import annotations

import numpy as np

#: Directions of the coarse search (a Fibonacci sphere).
SEARCH_DIRECTIONS = 4000


def _fibonacci(count: int) -> np.ndarray:
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (1.0 + 5**0.5) * i
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def _box_support(n: np.ndarray, center, rotation, half) -> np.ndarray:
    return n @ center + np.abs(n @ rotation) @ half


def _cylinder_support(n: np.ndarray, center, axis, half_length, radius) -> np.ndarray:
    along = n @ axis
    return n @ center + half_length * np.abs(along) + radius * np.sqrt(np.clip(1.0 - along**2, 0.0, None))


def _capsule_support(n: np.ndarray, p0, p1, radius) -> np.ndarray:
    return np.maximum(n @ p0, n @ p1) + radius


def penetration(support_a, support_b, hints: np.ndarray) -> float:
    """Penetration depth [m] of two convex bodies given their support functions ((N, 3) -> (N,)); < 0: apart.

    ``hints`` (M, 3) are directions tried besides the search (face normals, axes).
    """
    directions = np.concatenate([_fibonacci(SEARCH_DIRECTIONS), hints, -hints])
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)

    def overlap(n):
        return support_a(n) + support_b(-n)

    values = overlap(directions)
    best = directions[np.argsort(values)[:8]]
    step = 0.05
    for _ in range(40):  # pattern search on the sphere around the best directions
        tangent_a = np.cross(best, np.array([1.0, 0.0, 0.0]))
        small = np.linalg.norm(tangent_a, axis=1) < 0.1
        tangent_a[small] = np.cross(best[small], np.array([0.0, 1.0, 0.0]))
        tangent_a /= np.linalg.norm(tangent_a, axis=1, keepdims=True)
        tangent_b = np.cross(best, tangent_a)
        trials = [best] + [best + step * s * t for t in (tangent_a, tangent_b) for s in (-1.0, 1.0)]
        stacked = np.stack(trials)  # (5, M, 3)
        stacked /= np.linalg.norm(stacked, axis=2, keepdims=True)
        scores = overlap(stacked.reshape(-1, 3)).reshape(len(trials), -1)
        choice = np.argmin(scores, axis=0)
        best = stacked[choice, np.arange(stacked.shape[1])]
        if np.all(choice == 0):
            step /= 2
    return float(min(values.min(), overlap(best).min()))


def _obstacle_support(obstacle):
    """(support function, hint directions (M, 3)) of a :mod:`kgp.world.workspace` obstacle."""
    center = np.asarray(obstacle.center, dtype=float)
    shape = getattr(obstacle, "shape", "box")
    if shape == "sphere":
        return (lambda n: n @ center + obstacle.radius), np.zeros((0, 3))
    rotation = np.asarray(obstacle.rotation, dtype=float)
    if shape == "cylinder":
        axis = rotation[:, 2]
        return (lambda n: _cylinder_support(n, center, axis, obstacle.length / 2, obstacle.radius)), axis[None]
    half = np.asarray(obstacle.size, dtype=float) / 2
    return (lambda n: _box_support(n, center, rotation, half)), rotation.T


def box_base_penetration(box, base, model) -> float:
    """Deepest cut [m] of the obstacle ``box`` (a box, cylinder or sphere of :mod:`kgp.world.workspace`) into any
    static shape of the root link of ``model`` standing at ``base`` (3,) [m]; negative: the obstacle is apart
    from all of them (by at least that much)."""
    support_box, hints = _obstacle_support(box)

    base = np.asarray(base, dtype=float)
    depths = []
    for cylinder in model.cylinders:
        c, a = base + cylinder.center, cylinder.axis

        def support_cylinder(n, c=c, a=a, cylinder=cylinder):
            return _cylinder_support(n, c, a, cylinder.half_length, cylinder.radius)

        depths.append(penetration(support_cylinder, support_box, np.vstack([hints, a])))
    for capsule in (c for c in model.capsules if c.link == 0):
        p0, p1 = base + capsule.p0, base + capsule.p1

        def support_capsule(n, p0=p0, p1=p1, capsule=capsule):
            return _capsule_support(n, p0, p1, capsule.radius)

        depths.append(penetration(support_capsule, support_box, hints))
    return max(depths, default=-np.inf)
