"""The compact YAML of robowflex's serializer (MotionBenchMaker's problem sets): vectors and quaternions as
lists (``position: [x, y, z]``, ``orientation: [x, y, z, w]``, ``translation``, ``rotation``), a header only
for a frame other than ``world``. Written from the format's description (robowflex_library/src/yaml.cpp:
Point, Vector3 and Quaternion are flow sequences, a header is left out for ``world``); the fixtures under
tests/assets/moveit/ are hand-written: the compact files are the message-form files again."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from conftest import REPO
from kgp.errors import SceneError
from kgp.moveit import import_scene, parse_base, scene_obstacles
from moveit_mutations import import_every_mutation

ASSETS = REPO / "tests" / "assets" / "moveit"
SCENE, REQUEST = ASSETS / "cell_scene.yaml", ASSETS / "cell_request.yaml"
COMPACT_SCENE, COMPACT_REQUEST = ASSETS / "cell_scene_compact.yaml", ASSETS / "cell_request_compact.yaml"
BASE = "1.0,0.5,0.75,0.007882237934,0.023722144247,0.948688077107,0.315223829289"
JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")


def vector_nodes(node, prefix=()):
    """Key paths of every mapping that is a point, vector or quaternion ({x, y, z} or {x, y, z, w})."""
    if isinstance(node, dict):
        if set(node) in ({"x", "y", "z"}, {"x", "y", "z", "w"}):
            yield prefix
            return
        for key, child in node.items():
            yield from vector_nodes(child, prefix + (key,))
    elif isinstance(node, list):
        for index, child in enumerate(node):
            yield from vector_nodes(child, prefix + (index,))


def as_list(document, path):
    """``document`` with the vector at ``path`` written as the compact list, in x, y, z(, w) order."""
    changed = copy.deepcopy(document)
    parent = changed
    for key in path[:-1]:
        parent = parent[key]
    mapping = parent[path[-1]]
    parent[path[-1]] = [mapping[k] for k in "xyzw" if k in mapping]
    return changed


def imported(scene: dict, tmp_path, name="scene.yaml", request=None):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(scene))
    request_path = None
    if request is not None:
        request_path = tmp_path / f"request-{name}"
        request_path.write_text(yaml.safe_dump(request))
    return import_scene(path, "ur5", BASE, "cell", request_path)


def test_the_compact_scene_and_request_import_to_the_message_forms_workspace_and_query():
    message = import_scene(SCENE, "ur5", BASE, "cell", REQUEST)
    compact = import_scene(COMPACT_SCENE, "ur5", BASE, "cell", COMPACT_REQUEST)
    assert compact.workspace.to_yaml() == message.workspace.to_yaml()
    assert len(compact.workspace.obstacles) == 7
    assert np.array_equal(compact.start, message.start) and np.array_equal(compact.goal, message.goal)
    # either request with either scene: the robot state of the compact scene is the message scene's
    mixed = import_scene(COMPACT_SCENE, "ur5", BASE, "cell", REQUEST)
    assert np.array_equal(mixed.start, message.start) and np.array_equal(mixed.goal, message.goal)


def test_the_cli_writes_the_same_workspace_and_problem_from_either_form(tmp_path, capsys):
    from kgp.cli import _run

    outputs = {}
    for form, (scene, request) in {"message": (SCENE, REQUEST), "compact": (COMPACT_SCENE, COMPACT_REQUEST)}.items():
        folder = tmp_path / form
        folder.mkdir()
        argv = ["workspace", "import", str(scene), "--request", str(request), "--robot", "ur5", "--base", BASE,
                "--name", "cell", "--out", str(folder / "cell.yaml"), "--problem", str(folder / "pick.yaml")]
        assert _run(argv) == 0, capsys.readouterr().err
        outputs[form] = ((folder / "cell.yaml").read_text(), (folder / "pick.yaml").read_text())
    assert outputs["compact"] == outputs["message"]


def test_every_vector_and_quaternion_field_reads_alike_as_a_list_or_a_mapping(tmp_path):
    """Each point, vector and quaternion of the message-form files written as a list, one at a time and all at
    once: the same obstacles and query (orientations, translations, rotations, positions, corners, origins)."""
    scene, request = yaml.safe_load(SCENE.read_text()), yaml.safe_load(REQUEST.read_text())
    expected = import_scene(SCENE, "ur5", BASE, "cell", REQUEST)
    scene_paths, request_paths = list(vector_nodes(scene)), list(vector_nodes(request))
    assert {p[-1] for p in scene_paths} >= {"translation", "rotation", "position", "orientation"}
    assert {p[-1] for p in request_paths} == {"min_corner", "max_corner"}
    all_scene, all_request = scene, request
    for path in scene_paths:
        all_scene = as_list(all_scene, path)
    for path in request_paths:
        all_request = as_list(all_request, path)
    cases = [(as_list(scene, p), request) for p in scene_paths] + [(scene, as_list(request, p)) for p in request_paths]
    for index, (one_scene, one_request) in enumerate([*cases, (all_scene, all_request)]):
        got = imported(one_scene, tmp_path, f"s{index}.yaml", one_request)
        assert got.workspace.to_yaml() == expected.workspace.to_yaml(), index
        assert np.array_equal(got.start, expected.start) and np.array_equal(got.goal, expected.goal), index


def test_the_issues_refused_rotation_list_is_read_and_a_near_unit_list_is_normalised(tmp_path):
    scene = yaml.safe_load(COMPACT_SCENE.read_text())
    assert scene["fixed_frame_transforms"][0]["transform"]["rotation"] == [0, 0, 0, 1]
    scene["world"]["collision_objects"][4]["pose"]["orientation"] = [-0.1057, 0.6992, 0.1057, 0.6992]  # 4 digits
    bin_ = imported(scene, tmp_path).workspace.obstacles[-1]
    exact = import_scene(COMPACT_SCENE, "ur5", BASE, "cell").workspace.obstacles[-1]
    assert bin_.name == exact.name == "bin__2" and np.allclose(bin_.rotation, exact.rotation, atol=1e-4)


def objects(data):
    return data["world"]["collision_objects"]


def fixture(data):
    return objects(data)[1]


BAD_COMPACT = [
    (lambda d: fixture(d)["pose"].update(position=[0.55, 0.85]),
     "object 'fixture': pose.position must be a list of 3 numbers [x, y, z], got 2"),
    (lambda d: fixture(d)["pose"].update(orientation=[0, 0, 0, 1, 0]),
     "object 'fixture': pose.orientation must be a list of 4 numbers [x, y, z, w], got 5"),
    (lambda d: fixture(d)["pose"].update(orientation=[0, 0, 0.5, 0.5]), "object 'fixture': pose.orientation is not a unit quaternion"),
    (lambda d: fixture(d)["pose"].update(orientation=[0, 0, 0, 2.0]), "is not a unit quaternion (norm 2"),
    (lambda d: fixture(d)["pose"]["position"].__setitem__(2, float("nan")), "object 'fixture': pose.position.z must be finite"),
    (lambda d: fixture(d)["pose"]["position"].__setitem__(1, "0.85 m"), "pose.position.y must be a number, got '0.85 m'"),
    (lambda d: fixture(d)["pose"]["orientation"].__setitem__(3, None), "pose.orientation.w must be a number"),
    (lambda d: fixture(d)["primitive_poses"][2].update(position=[[0.0, 0.2, 0.1]]), "primitive pose.position must be a list of 3"),
    (lambda d: fixture(d)["primitive_poses"][0].update(orientation="0 0 0 1"),
     "orientation must be a mapping with x, y, z, w or a list [x, y, z, w], got '0 0 0 1'"),
    (lambda d: d["fixed_frame_transforms"][1]["transform"].update(translation=[1.2, 0.0, 0.7, 1.0]),
     "fixed_frame_transforms[1].transform.translation must be a list of 3 numbers"),
    (lambda d: d["fixed_frame_transforms"][1]["transform"].update(rotation=[]),
     "fixed_frame_transforms[1].transform.rotation must be a list of 4 numbers [x, y, z, w], got 0"),
    (lambda d: fixture(d)["primitives"][1].update(dimensions=[0.3]), "a cylinder needs 2 dimensions (height, radius [m])"),
    (lambda d: fixture(d)["primitives"][1].update(dimensions=[0.3, -0.05]), "object 'fixture' primitive 1: obstacle"),
    (lambda d: d.update(is_diff="true"), "is a diff"),
]


@pytest.mark.parametrize(("change", "needle"), BAD_COMPACT, ids=[needle[:40] for _, needle in BAD_COMPACT])
def test_a_malformed_compact_scene_is_refused_with_one_line(tmp_path, capsys, change, needle):
    from kgp.cli import _run

    data = yaml.safe_load(COMPACT_SCENE.read_text())
    change(data)
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SceneError) as caught:
        import_scene(path, "ur5", BASE, "cell")
    assert str(caught.value).startswith(f"{path}: ") and needle in str(caught.value), str(caught.value)
    out = tmp_path / "w.yaml"
    assert _run(["workspace", "import", str(path), "--robot", "ur5", "--base", BASE, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and not out.exists()


@pytest.mark.parametrize(("change", "needle"), [
    (lambda d: d["start_state"]["joint_state"].update(position=[1.2]), "start_state.joint_state: 2 names but 1 positions"),
    (lambda d: d["start_state"]["joint_state"].update(position=[1.2, "a"]), "position of finger_joint must be a number"),
    (lambda d: d["goal_constraints"][0]["joint_constraints"].pop(3), "no joint_constraints for wrist_1_joint"),
])
def test_a_malformed_compact_request_is_refused_with_one_line(tmp_path, change, needle):
    data = yaml.safe_load(COMPACT_REQUEST.read_text())
    change(data)
    path = tmp_path / "request.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SceneError) as caught:
        import_scene(COMPACT_SCENE, "ur5", BASE, "cell", path)
    assert needle in str(caught.value) and "\n" not in str(caught.value), str(caught.value)


def test_a_left_out_header_is_world_where_the_scene_has_it_else_the_planning_frame():
    """robowflex leaves out a header in frame world: with the planning frame named elsewhere ("cell"), a
    header-less object sits in world's fixed frame; a scene that knows no world keeps it in the planning frame."""
    from kgp.moveit.scene import scene_frames

    scene = yaml.safe_load(COMPACT_SCENE.read_text())
    assert scene_frames(scene).planning == "world"  # no header anywhere: world, robowflex's default
    world = {"translation": [0.1, 0.2, 0.3], "rotation": [0.0, 0.0, 0.0, 1.0]}
    in_cell = {"fixed_frame_transforms": [{"header": {"frame_id": "cell"}, "child_frame_id": "world", "transform": world}],
               "world": {"collision_objects": []}}
    frames = scene_frames(in_cell)
    assert frames.planning == "cell"
    assert np.array_equal(frames.resolve(None, "object"), frames.fixed["world"])
    assert np.array_equal(frames.resolve(None, "object")[:3, 3], [0.1, 0.2, 0.3])
    no_world = {"world": {"collision_objects": [{"header": {"frame_id": "base_link"}, "id": "a"}]}}
    assert scene_frames(no_world).planning == "base_link"
    assert np.array_equal(scene_frames(no_world).resolve(None, "object"), np.eye(4))
    # the compact scene without its fixed frames (and the post, which was in one): the same obstacles
    compact = import_scene(COMPACT_SCENE, "ur5", BASE, "cell").workspace
    plain = copy.deepcopy(scene)
    plain.pop("fixed_frame_transforms")
    objects(plain).pop(2)
    assert [o.to_dict() for o in scene_obstacles(plain, parse_base(BASE))] == [
        o.to_dict() for o in compact.obstacles if o.name != "post"]


def test_every_single_mutation_of_the_compact_files_is_imported_or_refused_in_one_line():
    """Each node of both compact files deleted or replaced by junk (lists of the wrong length included)."""
    scene, request = yaml.safe_load(COMPACT_SCENE.read_text()), yaml.safe_load(COMPACT_REQUEST.read_text())
    junk = [None, "x", [], {}, -1.0, float("nan"), True, [1, 2], [0, 0, 0, 1, 0], [0, 0, 0, 1]]
    assert import_every_mutation(scene, request, parse_base(BASE), JOINTS, junk, root=False) > 1500
