"""Workspace templates: every scene is a pure function of its seed, so it can be regenerated.

``disassembly``, ``round`` and ``random`` are the paper's cell and its variants
(:mod:`kgp.scenes.disassembly`); the scene families ``shelf``, ``bin``, ``cage``, ``table`` and
``table-under`` (one module each) stand on a :class:`~kgp.scenes.common.Mount` and publish their
task regions (:class:`kgp.world.regions.TaskRegion`). docs/workspaces.md has a picture of each.
"""

from __future__ import annotations

import inspect

from kgp.errors import InputError
from kgp.scenes.bin import bin_scene
from kgp.scenes.cage import cage
from kgp.scenes.common import MOUNT_KINDS, Mount
from kgp.scenes.disassembly import DISASSEMBLY_ITEMS, TABLE, disassembly, disassembly_round, random_boxes, rounded
from kgp.scenes.shelf import shelf
from kgp.scenes.table import table, table_under
from kgp.world.workspace import Workspace

__all__ = ["DISASSEMBLY_ITEMS", "FAMILIES", "MOUNT_KINDS", "TABLE", "TEMPLATES", "Mount", "bin_scene", "cage", "disassembly",
           "disassembly_round", "make_workspace", "random_boxes", "rounded", "shelf", "table", "table_under"]

TEMPLATES = {
    "disassembly": disassembly,
    "random": random_boxes,
    "round": disassembly_round,
    "shelf": shelf,
    "bin": bin_scene,
    "cage": cage,
    "table": table,
    "table-under": table_under,
}
#: The scene families: templates that stand on a mount and publish task regions.
FAMILIES = ("shelf", "bin", "cage", "table", "table-under")


def make_workspace(template: str, seed: int, name: str | None = None, mount: Mount | str | None = None) -> Workspace:
    """A workspace from the template called ``template`` (see :data:`TEMPLATES`).

    ``mount`` (a :class:`Mount` or its text, e.g. ``pedestal:0.8``) is for the scene families; None lets
    the seed draw one.
    """
    try:
        factory = TEMPLATES[template]
    except KeyError:
        raise InputError(f"unknown template {template!r}; allowed: {', '.join(TEMPLATES)}") from None
    if mount is not None:
        if "mount" not in inspect.signature(factory).parameters:
            raise InputError(f"template {template!r} has a fixed mount (the paper's table); --mount is for {', '.join(FAMILIES)}")
        return factory(seed, name=name, mount=mount)
    return factory(seed, name=name)
