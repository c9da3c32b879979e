"""A cell with cylinders and spheres around the arm, shared by the tests of every stage that handles them."""

from __future__ import annotations

from kgp.scenes import TABLE
from kgp.world.workspace import Box, Cylinder, Sphere, Workspace


def round_workspace(name: str = "round") -> Workspace:
    """The table, an upright pipe, a tilted bar, a lying drum, two balls and a box, all within the UR5e's reach."""
    return Workspace(name, obstacles=(
        TABLE,
        Cylinder("pipe", (0.45, 0.25, 0.25), 0.06, 0.5),
        Cylinder("bar", (0.35, -0.3, 0.35), 0.04, 0.6, (1.2, 0.3, 0.5)),
        Cylinder("drum", (-0.3, 0.4, 0.15), 0.15, 0.3, (1.5708, 0.0, 0.4)),
        Sphere("ball", (0.3, 0.0, 0.55), 0.1),
        Sphere("knob", (-0.35, -0.35, 0.3), 0.07),
        Box("crate", (-0.1, -0.5, 0.1), (0.2, 0.2, 0.2)),
    ), robot="ur5e")
