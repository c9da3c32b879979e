"""How conservative are the UR5's capsules? Self-collision of kgp's capsules against ur_description's collision meshes.

    pip install python-fcl trimesh            # not kgp dependencies: this script only
    pip download --no-deps example-robot-data  # its wheel holds ur_description (UR5 meshes)
    python tools/capsules_vs_meshes.py --meshes PATH/robots/ur_description --samples 20000

Seeded uniform configurations of the UR5 (CB3) within kgp's joint limits, no obstacles. Each is
checked for self-collision twice, over the same link pairs (every pair with shapes but a parent
and its child, docs/robot.md "Self pairs"): by kgp's fast checker on its capsules, and by FCL
on the triangle meshes of ur_description's ``ur5_robot.urdf`` (what MoveIt checks), posed by that
URDF's own joint origins and axes. The two models' flanges are compared first (the same robot,
the same joint zero). Prints how many configurations each refuses, how many only the capsules
refuse (conservative) and how many only the meshes refuse (the capsules miss), per pair.
"""

from __future__ import annotations

import argparse
import collections
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from kgp.collision import CollisionChecker
from kgp.world.rotations import rpy_matrix
from kgp.world.workspace import Workspace

LINKS = ("base_link", "shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link")


def mesh_chain(root: Path):
    """(joints as (parent, child, origin (4, 4), axis (3,) or None), collision mesh path per link) of ur5_robot.urdf."""
    tree = ET.parse(root / "urdf" / "ur5_robot.urdf").getroot()
    joints = []
    for joint in tree.findall("joint"):
        origin = joint.find("origin")
        frame = np.eye(4)
        if origin is not None:
            frame[:3, :3] = rpy_matrix([float(v) for v in origin.get("rpy", "0 0 0").split()])
            frame[:3, 3] = [float(v) for v in origin.get("xyz", "0 0 0").split()]
        axis = joint.find("axis")
        moving = joint.get("type") != "fixed"
        joints.append((joint.find("parent").get("link"), joint.find("child").get("link"), frame,
                       np.array([float(v) for v in axis.get("xyz").split()]) if moving else None))
    meshes = {}
    for link in tree.findall("link"):
        mesh = link.find("collision/geometry/mesh")
        if mesh is not None:
            meshes[link.get("name")] = root / mesh.get("filename").split("ur_description/", 1)[1]
    return joints, meshes


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis
    c, s, t = np.cos(angle), np.sin(angle), 1 - np.cos(angle)
    out = np.eye(4)
    out[:3, :3] = [[t * x * x + c, t * x * y - s * z, t * x * z + s * y], [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
                   [t * x * z - s * y, t * y * z + s * x, t * z * z + c]]
    return out


def frames(joints, q: np.ndarray) -> dict[str, np.ndarray]:
    """Link poses in ``base_link``'s frame; joints in file order, each after its parent (ur5_robot.urdf)."""
    out = {"base_link": np.eye(4), "world": np.eye(4)}
    moving = iter(q)
    pending = list(joints)
    while pending:
        for entry in list(pending):
            parent, child, origin, axis = entry
            if parent in out:
                out[child] = out[parent] @ origin @ (rotation(axis, next(moving)) if axis is not None else np.eye(4))
                pending.remove(entry)
    return out


def main() -> None:
    import fcl
    import trimesh

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--meshes", type=Path, required=True, help="ur_description's folder (urdf/, meshes/)")
    parser.add_argument("--samples", type=int, default=20000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    joints, paths = mesh_chain(args.meshes)
    models = {}
    for link in LINKS:
        mesh = trimesh.load(paths[link], force="mesh")
        bvh = fcl.BVHModel()
        bvh.beginModel(len(mesh.vertices), len(mesh.faces))
        bvh.addSubModel(mesh.vertices, mesh.faces)
        bvh.endModel()
        models[link] = bvh
    checker = CollisionChecker(Workspace("arm", robot="ur5"))
    scene = checker._backend.scene  # the pairs the checker tests, by link name
    names = scene.model.links
    tested = sorted({tuple(sorted((names[a], names[b]))) for a, b in scene.model.self_pairs()})
    qs = checker.robot.sample(np.random.default_rng(args.seed), args.samples)
    # the same robot: the flange of both models agree up to ur_description's base (base_link turned by pi)
    flip = rotation(np.array([0.0, 0.0, 1.0]), np.pi)
    gap = max(float(np.linalg.norm((flip @ frames(joints, q)["tool0"])[:3, 3] - checker.robot.tool_positions(q)))
              for q in qs[:200])
    print(f"flange of the mesh URDF vs kgp's UR5 FK: {gap * 1000:.2e} mm over 200 configurations")
    capsule_free = checker.is_valid_batch(qs)
    mesh_free = np.ones(len(qs), dtype=bool)
    only_capsules, only_meshes = collections.Counter(), collections.Counter()
    request = fcl.CollisionRequest()
    for i, q in enumerate(qs):
        poses = frames(joints, q)
        objects = {link: fcl.CollisionObject(models[link], fcl.Transform(poses[link][:3, :3], poses[link][:3, 3])) for link in LINKS}
        hit = {pair for pair in tested if fcl.collide(objects[pair[0]], objects[pair[1]], request, fcl.CollisionResult()) > 0}
        mesh_free[i] = not hit
        capsule_hits = {tuple(sorted(c[:2])) for c in checker.contacts(q)} if not capsule_free[i] else set()
        for pair in capsule_hits - hit:
            only_capsules[pair] += 1
        for pair in hit - capsule_hits:
            only_meshes[pair] += 1
    n = len(qs)
    print(f"{n} uniform UR5 configurations, self-collision only, {len(tested)} pairs")
    print(f"  refused by the capsules {np.mean(~capsule_free):.1%}, by the meshes {np.mean(~mesh_free):.1%}")
    print(f"  refused by the capsules only {np.mean(~capsule_free & mesh_free):.1%} (conservative); "
          f"by the meshes only {np.mean(capsule_free & ~mesh_free):.2%} (the capsules miss)")
    for title, counts in (("pairs the capsules refuse and the meshes do not", only_capsules),
                          ("pairs the meshes refuse and the capsules do not", only_meshes)):
        print(f"  {title} (share of configurations):")
        for pair, count in counts.most_common(8):
            print(f"    {pair[0]} - {pair[1]}: {count / n:.2%}")
    checker.close()


if __name__ == "__main__":
    main()
