"""The renderer draws cylinders and spheres (pybullet GEOM_CYLINDER / GEOM_SPHERE visuals)."""

from __future__ import annotations

import numpy as np

from kgp.pictures.render import SceneRenderer
from kgp.world.workspace import Workspace
from round_workspace import round_workspace


def test_cylinders_and_spheres_are_drawn():
    full = round_workspace()
    frames = {}
    for label, workspace in (("all", full), ("no ball", Workspace("w", obstacles=tuple(o for o in full.obstacles if o.name != "ball"), robot="ur5e")),
                             ("no pipe", Workspace("w", obstacles=tuple(o for o in full.obstacles if o.name != "pipe"), robot="ur5e"))):
        with SceneRenderer(workspace, width=160, height=120) as renderer:
            frames[label] = renderer.frame(np.zeros(6)).astype(float)
    for missing in ("no ball", "no pipe"):
        changed = np.abs(frames["all"] - frames[missing]).max(axis=-1) > 30
        assert changed.sum() > 20, missing  # the shape covers pixels of its own
