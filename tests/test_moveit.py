"""Importing MoveIt planning scenes (tests/assets/moveit/): the imported obstacles' surfaces are where the
scene puts them, in the robot's base frame; malformed scenes and requests are refused with one line each.

The expected poses are computed here independently of kgp (scipy's quaternions, 4x4 products of the
scene's own numbers); the imported obstacles are judged by their own fields (centre, rotation, sizes).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation

from conftest import REPO
from kgp.errors import SceneError
from kgp.moveit import import_scene, sanitized
from moveit_mutations import import_every_mutation

ASSETS = REPO / "tests" / "assets" / "moveit"
SCENE, REQUEST = ASSETS / "cell_scene.yaml", ASSETS / "cell_request.yaml"
#: The UR5's base frame in the scene's planning frame (the scene file's header says so).
BASE = "1.0,0.5,0.75,0.007882237934,0.023722144247,0.948688077107,0.315223829289"


def transform(position, quaternion) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = Rotation.from_quat(quaternion).as_matrix() if np.any(quaternion) else np.eye(3)
    out[:3, 3] = position
    return out


def pose(message) -> np.ndarray:
    p, o = message["position"], message["orientation"]
    return transform([p["x"], p["y"], p["z"]], [o["x"], o["y"], o["z"], o["w"]])


def expected_primitives() -> list[tuple[str, str, list, np.ndarray]]:
    """(kgp name, type, dimensions, frame in the base frame (4, 4)) of every primitive of the scene file."""
    scene = yaml.safe_load(SCENE.read_text())
    values = [float(v) for v in BASE.split(",")]
    to_base = np.linalg.inv(transform(values[:3], values[3:]))
    frames = {"world": np.eye(4)}
    for entry in scene["fixed_frame_transforms"]:
        t = entry["transform"]
        frames[entry["child_frame_id"]] = transform([t["translation"][k] for k in "xyz"], [t["rotation"][k] for k in "xyzw"])
    names = {"box": "box", 1: "box", 2: "sphere", 3: "cylinder"}
    out = []
    for obj in scene["world"]["collision_objects"]:
        own = pose(obj["pose"]) if "pose" in obj else np.eye(4)
        many = len(obj["primitives"]) > 1
        for k, (primitive, shape) in enumerate(zip(obj["primitives"], obj["primitive_poses"])):
            name = sanitized(f"{obj['id']}.{k}" if many else obj["id"], set())
            frame = to_base @ frames[obj["header"]["frame_id"].lstrip("/")] @ own @ pose(shape)
            out.append((name, names[primitive["type"]], primitive["dimensions"], frame))
    return out


def surface_samples(kind: str, dims: list, rng: np.random.Generator, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Points on the primitive's surface and their outward normals, in its own frame, away from edges."""
    points, normals = [], []
    for _ in range(n):
        if kind == "sphere":
            normal = rng.normal(size=3)
            normal /= np.linalg.norm(normal)
            points.append(dims[0] * normal)
            normals.append(normal)
        elif kind == "box":
            half = np.asarray(dims) / 2
            axis, sign = rng.integers(3), rng.choice([-1.0, 1.0])
            point = rng.uniform(-0.9, 0.9, 3) * half
            point[axis] = sign * half[axis]
            normal = np.zeros(3)
            normal[axis] = sign
            points.append(point)
            normals.append(normal)
        else:  # cylinder: [height, radius] about z
            height, radius = dims
            if rng.random() < 0.6:
                angle = rng.uniform(0, 2 * np.pi)
                normal = np.array([np.cos(angle), np.sin(angle), 0.0])
                points.append(radius * normal + [0, 0, rng.uniform(-0.45, 0.45) * height])
            else:
                r, angle, sign = 0.9 * radius * np.sqrt(rng.random()), rng.uniform(0, 2 * np.pi), rng.choice([-1.0, 1.0])
                normal = np.array([0.0, 0.0, sign])
                points.append([r * np.cos(angle), r * np.sin(angle), sign * height / 2])
            normals.append(normal)
    return np.asarray(points), np.asarray(normals)


def signed_distance(obstacle, points: np.ndarray) -> np.ndarray:
    """Signed distance [m] of points (N, 3) to an imported obstacle, from its own centre, rotation and sizes."""
    local = (points - np.asarray(obstacle.center)) @ obstacle.rotation
    if obstacle.shape == "sphere":
        return np.linalg.norm(local, axis=1) - obstacle.radius
    if obstacle.shape == "box":
        q = np.abs(local) - np.asarray(obstacle.size) / 2
    else:
        q = np.stack([np.hypot(local[:, 0], local[:, 1]) - obstacle.radius, np.abs(local[:, 2]) - obstacle.length / 2], axis=1)
    return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)


def test_every_primitive_surface_is_where_the_scene_says_in_the_base_frame():
    imported = import_scene(SCENE, "ur5", BASE, "cell").workspace
    expected = expected_primitives()
    assert [o.name for o in imported.obstacles] == [e[0] for e in expected] == [
        "table", "fixture.0", "fixture.1", "fixture.2", "post", "ball", "bin__2"]
    assert [o.shape for o in imported.obstacles] == [e[1] for e in expected]
    assert imported.base == (0.0, 0.0, 0.0) and imported.robot == "ur5"
    rng = np.random.default_rng(11)
    for obstacle, (name, kind, dims, frame) in zip(imported.obstacles, expected):
        local_points, local_normals = surface_samples(kind, dims, rng)
        points = local_points @ frame[:3, :3].T + frame[:3, 3]
        normals = local_normals @ frame[:3, :3].T
        assert np.abs(signed_distance(obstacle, points)).max() < 1e-9, name
        assert obstacle.contains(points - 1e-7 * normals).all(), name
        assert not obstacle.contains(points + 1e-7 * normals).any(), name


def test_the_request_gives_start_over_the_scene_state_and_the_joint_goal():
    imported = import_scene(SCENE, "ur5", BASE, "cell", REQUEST)
    assert np.array_equal(imported.start, [1.2, -1.9, 1.6, -1.2, -1.5708, 0.0])  # pan from the request, the rest from the scene
    assert np.array_equal(imported.goal, [-2.8, -1.2, 1.6, -1.2, -1.5708, 0.5])  # finger_joint ignored


def test_a_wrapped_scene_reads_the_same(tmp_path):
    wrapped = tmp_path / "response.yaml"
    wrapped.write_text(yaml.safe_dump({"scene": yaml.safe_load(SCENE.read_text())}))
    assert import_scene(wrapped, "ur5", BASE, "cell").workspace.to_yaml() == import_scene(SCENE, "ur5", BASE, "cell").workspace.to_yaml()


def test_base_without_rotation_and_a_shipped_robot_by_name():
    imported = import_scene(SCENE, "ur5e", "1.0,0.5,0.8", "cell").workspace
    table = imported.obstacles[0]
    assert np.allclose(table.center, (0.0, 0.0, -0.1), atol=1e-15) and np.allclose(table.rpy, 0.0, atol=1e-15)


def test_a_robot_given_by_urdf_path_and_its_joint_names(tmp_path):
    arm6 = str(REPO / "tests" / "assets" / "arm6.urdf")
    imported = import_scene(SCENE, arm6, BASE, "cell").workspace
    assert imported.robot == arm6 and len(imported.obstacles) == 7
    with pytest.raises(SceneError, match="start_state: no position for"):  # the request names the UR5's joints
        import_scene(SCENE, arm6, BASE, "cell", REQUEST)


def mutated(tmp_path, change, source=SCENE, name="scene.yaml"):
    data = yaml.safe_load(source.read_text())
    change(data)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def objects(data):
    return data["world"]["collision_objects"]


def fixture(data):
    return objects(data)[1]


BAD_SCENES = [
    (lambda d: objects(d)[0].update(meshes=[{"triangles": [], "vertices": []}]), "object 'table': has meshes"),
    (lambda d: objects(d)[0].update(planes=[{"coef": [0, 0, 1, 0]}]), "object 'table': has planes"),
    (lambda d: fixture(d)["primitives"][1].update(type=4), "object 'fixture' primitive 1: type cone is not supported"),
    (lambda d: objects(d)[0]["primitives"][0].update(type=9), "object 'table': unknown type 9 is not supported"),
    (lambda d: objects(d)[0]["primitives"][0].update(type="capsule"), "unknown type 'capsule'"),
    (lambda d: objects(d)[0]["primitives"][0].pop("dimensions"), "object 'table' has no 'dimensions'"),
    (lambda d: fixture(d)["primitives"][1].update(dimensions=[0.3]), "a cylinder needs 2 dimensions (height, radius [m])"),
    (lambda d: objects(d)[0]["primitives"][0].update(dimensions=[1.6, -1.6, 0.05]), "object 'table': obstacle 'table': size"),
    (lambda d: fixture(d)["pose"]["orientation"].update(w=0.5), "object 'fixture': pose.orientation is not a unit quaternion"),
    (lambda d: fixture(d)["primitive_poses"][2]["orientation"].update(x=1.0), "primitive 2: primitive pose.orientation is not a unit"),
    (lambda d: fixture(d)["pose"].pop("orientation"), "object 'fixture': pose has no 'orientation'"),
    (lambda d: fixture(d)["pose"]["position"].update(z=float("nan")), "pose.position.z must be finite"),
    (lambda d: objects(d)[2]["header"].update(frame_id="tool0"), "object 'post': frame 'tool0' is not the planning frame"),
    (lambda d: d["fixed_frame_transforms"][1]["header"].update(frame_id="odom"),
     "fixed_frame_transforms[1] (child 'cell') is given in frame 'odom', not the planning frame 'world'"),
    (lambda d: fixture(d)["primitive_poses"].pop(), "object 'fixture': 3 primitives but 2 primitive_poses"),
    (lambda d: objects(d)[0].pop("id"), "world.collision_objects[0] has no id"),
    (lambda d: objects(d)[0].update(operation=1), "object 'table': operation REMOVE"),
    (lambda d: objects(d)[0].update(primitives=[], primitive_poses=[]), "object 'table': has no primitives"),
    (lambda d: objects(d).append(copy.deepcopy(objects(d)[0])), "object 'table' is given twice"),
    (lambda d: d.pop("world"), "the planning scene has no 'world'"),
    (lambda d: d.update(is_diff=True), "is a diff"),
    (lambda d: d["world"]["octomap"]["octomap"].update(data=[1, 2, 3]), "world.octomap holds an octomap"),
    (lambda d: d["robot_state"].update(attached_collision_objects=[{"link_name": "forearm_link", "object": {"id": "cup"}}]),
     "an object attached to 'forearm_link'; kgp carries a tool on 'tool0' or 'wrist_3_link' only"),
    (lambda d: d["robot_state"].update(attached_collision_objects=[{"link_name": "tool0", "object": {"id": "cup"}}]),
     "attached object 'cup': give one or more primitives"),
    (lambda d: objects(d)[0]["primitive_poses"][0]["position"].update(z=0.76), "obstacle 'table' swallows the robot base"),
]


@pytest.mark.parametrize(("change", "needle"), BAD_SCENES, ids=[needle[:40] for _, needle in BAD_SCENES])
def test_a_malformed_scene_is_refused_with_one_line(tmp_path, capsys, change, needle):
    from kgp.cli import _run

    path = mutated(tmp_path, change)
    with pytest.raises(SceneError) as caught:
        import_scene(path, "ur5", BASE, "cell")
    assert str(caught.value).startswith(f"{path}: ") and needle in str(caught.value), str(caught.value)
    out = tmp_path / "w.yaml"
    assert _run(["workspace", "import", str(path), "--robot", "ur5", "--base", BASE, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("kgp: error: ") and needle in err and not out.exists()


def test_every_single_mutation_of_scene_and_request_is_imported_or_refused_in_one_line():
    """Each node of both files deleted or replaced by junk of another type: kgp's own error or a valid result, nothing else."""
    from kgp.moveit import parse_base
    from kgp.robot import get_robot

    scene, request = yaml.safe_load(SCENE.read_text()), yaml.safe_load(REQUEST.read_text())
    base, joints = parse_base(BASE), get_robot("ur5").joint_names
    junk = [None, "x", [], {}, -1.0, 1e308, True, [1, 2]]
    assert import_every_mutation(scene, request, base, joints, junk) > 3000


def start_state(d):
    return d["start_state"]["joint_state"]


def goal(d):
    return d["goal_constraints"][0]


BAD_REQUESTS = [
    (lambda d: goal(d)["joint_constraints"].pop(2), "goal_constraints[0]: no joint_constraints for elbow_joint"),
    (lambda d: d["goal_constraints"].append(copy.deepcopy(goal(d))), "goal_constraints has 2 entries"),
    (lambda d: goal(d).update(position_constraints=[{"link_name": "tool0"}]), "goal_constraints[0] has position_constraints"),
    (lambda d: start_state(d).update(position=[1.2]), "start_state.joint_state: 2 names but 1 positions"),
    (lambda d: goal(d)["joint_constraints"][0].update(position=4.0), "goal is outside the joint limits at shoulder_pan_joint"),
    (lambda d: goal(d)["joint_constraints"][1].pop("position"), "joint_constraints[1] has no 'position'"),
]


@pytest.mark.parametrize(("change", "needle"), BAD_REQUESTS, ids=[needle[:40] for _, needle in BAD_REQUESTS])
def test_a_malformed_request_is_refused_with_one_line(tmp_path, capsys, change, needle):
    from kgp.cli import _run

    path = mutated(tmp_path, change, REQUEST, "request.yaml")
    argv = ["workspace", "import", str(SCENE), "--request", str(path), "--robot", "ur5", "--base", BASE,
            "--out", str(tmp_path / "w.yaml"), "--problem", str(tmp_path / "p.yaml")]
    assert _run(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and not (tmp_path / "p.yaml").exists()


@pytest.mark.parametrize(("extra", "needle"), [
    (["--problem", "p.yaml"], "--problem writes the request's start and goal; give --request too"),
    (["--request", str(REQUEST), "--problem", "w.yaml"], "--out and --problem are the same file"),
])
def test_the_import_options_are_checked_before_any_file_is_written(tmp_path, capsys, monkeypatch, extra, needle):
    from kgp.cli import _run

    monkeypatch.chdir(tmp_path)
    assert _run(["workspace", "import", str(SCENE), "--robot", "ur5", "--base", BASE, "--out", "w.yaml", *extra]) == 2
    assert needle in capsys.readouterr().err and not list(tmp_path.iterdir())


def test_a_robot_joint_missing_from_both_states_is_named(tmp_path):
    scene = mutated(tmp_path, lambda d: [d["robot_state"]["joint_state"][key].pop(5) for key in ("name", "position")])
    with pytest.raises(SceneError, match="start_state: no position for wrist_3_joint"):
        import_scene(scene, "ur5", BASE, "cell", REQUEST)


@pytest.mark.parametrize(("base", "needle"), [
    ("1,2", "--base must be 3 or 7 finite numbers"),
    ("1,2,3,0,0,0,2", "not a unit quaternion"),
    ("a,b,c", "--base must be x,y,z"),
])
def test_a_bad_base_is_refused(base, needle):
    with pytest.raises(SceneError, match=needle):
        import_scene(SCENE, "ur5", base, "cell")


def test_names_follow_the_workspace_rule_and_stay_unique():
    taken: set[str] = set()
    assert [sanitized(n, taken) for n in ("bin #2", "bin_#2", "-x", "", "a" * 80, "a" * 80)] == [
        "bin__2", "bin__2-2", "_-x", "object", "a" * 64, "a" * 62 + "-2"]


def test_import_then_plan_and_bench_the_problem_end_to_end(tmp_path, capsys):
    """kgp workspace import -> kgp plan --problem -> kgp bench --problems, with real OMPL; paths re-validated."""
    from kgp.bench.report import read_runs_csv
    from kgp.cli import _run
    from kgp.collision import CollisionChecker
    from kgp.planner.pathfile import read_path
    from kgp.world.problem import load_problem
    from kgp.world.workspace import load_workspace

    folder = tmp_path / "cell"
    folder.mkdir()
    workspace_file, problem_file = folder / "cell.yaml", folder / "pick.yaml"
    assert _run(["workspace", "import", str(SCENE), "--request", str(REQUEST), "--robot", "ur5", "--base", BASE,
                 "--out", str(workspace_file), "--problem", str(problem_file)]) == 0, capsys.readouterr().err
    assert "7 obstacles: 3 box, 2 cylinder, 2 sphere" in " ".join(capsys.readouterr().out.split())
    assert "format: kgp-workspace/3" in workspace_file.read_text() and "workspace: cell.yaml" in problem_file.read_text()
    problem = load_problem(problem_file)
    assert np.array_equal(problem.start, [1.2, -1.9, 1.6, -1.2, -1.5708, 0.0])
    path_file = tmp_path / "path.json"
    assert _run(["plan", "--problem", str(problem_file), "--planner", "rrtconnect", "--time", "5", "--out", str(path_file)]) == 0
    document = read_path(path_file)
    assert document["success"] and document["workspace"] == "cell" and len(document["waypoints"]) > 2
    workspace = load_workspace(workspace_file)
    for backend in ("fast", "pybullet"):
        with CollisionChecker(workspace, backend=backend) as checker:
            assert not checker.is_motion_valid(problem.start, problem.goal)  # the post is in the way
            assert checker.is_path_valid(document["waypoints"]), backend
    out = tmp_path / "bench"
    capsys.readouterr()
    # a margin row with no model for the UR5: its reference is a long RRT* run's cost
    assert _run(["bench", "--problems", str(folder), "--planners", "none", "--against", "rrtconnect", "bitstar",
                 "--margins", "0.3", "--max-time", "2", "--reference-time", "1", "--out", str(out), "--jobs", "1"]) == 0, \
        capsys.readouterr().err
    records = read_runs_csv(out / "runs.csv")
    assert [(r["workspace"], r["problem"], r["planner"]) for r in records] == [("cell", 0, "rrtconnect"), ("cell", 0, "bitstar@30%")]
    assert records[0]["success"], records[0]
    assert records[1]["reference_source"] in ("rrtstar-long", "none")
