"""Every single mutation of a MoveIt scene and request, for the import tests of both YAML forms."""

from __future__ import annotations

import copy

from kgp.errors import InputError
from kgp.moveit import request_query, scene_obstacles
from kgp.world.workspace import Workspace

DELETE = "<delete>"


def node_paths(node, prefix=(), root: bool = True):
    """Every key path of a parsed YAML document (the root's ``()`` too when ``root``)."""
    if root:
        yield prefix
    children = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, child in children:
        yield from node_paths(child, prefix + (key,))


def mutated(document, path, value):
    """A copy of ``document`` with the node at ``path`` deleted (:data:`DELETE`) or replaced by ``value``."""
    if not path:
        return value
    changed = copy.deepcopy(document)
    parent = changed
    for key in path[:-1]:
        parent = parent[key]
    if value == DELETE:
        parent.pop(path[-1])
    else:
        parent[path[-1]] = value
    return changed


def import_every_mutation(scene, request, base, joints, junk, root: bool = True) -> int:
    """Each node of both documents deleted or replaced by each of ``junk``, imported: kgp's own one-line
    error or a valid result, nothing else. Returns the number of cases."""
    cases = 0
    for which, document in (("scene", scene), ("request", request)):
        for path in list(node_paths(document, root=root)):
            for value in [DELETE, *junk]:
                changed = mutated(document, path, value)
                cases += 1
                try:
                    if which == "scene":
                        Workspace("cell", obstacles=tuple(scene_obstacles(changed, base)), robot="ur5")
                        request_query(request, changed, joints)
                    else:
                        request_query(changed, scene, joints)
                except InputError as exc:
                    assert "\n" not in str(exc), (which, path, value)
    return cases
