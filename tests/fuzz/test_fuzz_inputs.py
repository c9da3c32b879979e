"""Fuzzing the readers of issue 23: robot URDFs, MoveIt scenes and requests, problem files.

Seeded mutations of the shipped UR5e URDF (numbers, limits, names, shapes, joint types,
deleted and repeated elements, XML entity bombs, deep nesting, sizes around the cap), of
the MoveIt test scene and request (any field set to an odd value, deleted or repeated;
the YAML mutations of :mod:`test_fuzz`) and of a problem file (its workspace a FIFO, a
device, a folder, a missing file; odd starts, goals and joint names) are fed to
``kgp workspace check`` / ``kgp plan`` (URDFs), ``kgp workspace import --request --problem``
(MoveIt) and ``kgp plan --problem`` / ``kgp bench --problems`` (problem files). Every run
ends in exit 0 with a correct result (the files written load, every limit holds, a path
avoids every obstacle), exit 1 only for a plan that found no path (said in its table), or
exit 2 with one line; never a traceback or an internal error; within
:data:`TIME_BOUND_S` per run and :data:`MEMORY_GROWTH_MIB` of memory over the driver's
own; every input file unchanged. The cases run in :mod:`_driver`, as in :mod:`test_fuzz`;
``KGP_FUZZ_EXAMPLES`` and ``KGP_FUZZ_SEED`` scale and seed them alike.
"""

from __future__ import annotations

import copy
import json
import os
import random
import re
import shutil
from pathlib import Path

import numpy as np
import yaml
from test_fuzz import EXAMPLES, ODD_NAMES, SEED, check, digest, mutate_yaml, run_driver

from conftest import REPO, SHIPPED

#: Bound of every run [s], and of the driver's peak memory over what it held before the first case [MiB].
TIME_BOUND_S = 15.0  # a hang guard, not a timing: 5 s failed once (5.06 s) on the 2 cores at load ~4
MEMORY_GROWTH_MIB = 500.0
URDF = REPO / "src" / "kgp" / "assets" / "ur5e.urdf"
MOVEIT = REPO / "tests" / "assets" / "moveit"
SCENE, REQUEST = MOVEIT / "cell_scene.yaml", MOVEIT / "cell_request.yaml"
BASE = "1.0,0.5,0.75,0.007882237934,0.023722144247,0.948688077107,0.315223829289"
START, GOAL = [-1.0, -1.2, 1.0, -1.4, -1.57, 0.0], [1.0, -1.2, 1.0, -1.4, -1.57, 0.0]
WORKSPACE_YAML = """\
format: kgp-workspace/1
name: cell
robot: {robot}
base: [0.0, 0.0, 0.0]
obstacles:
- {{name: table, center: [0.55, 0.0, -0.03], size: [1.4, 1.6, 0.06]}}
- {{name: post, center: [0.0, 0.6, 0.4], size: [0.1, 0.1, 0.8]}}
"""

URDF_NUMBERS = ["nan", "inf", "-inf", "1e300", "-1e300", "1e5", "-1e5", "0", "-0", "abc", "", "1 2", "12.6", "-12.6", "12.5",
                "1e-300", "3.141592654", "-6.283185307"]
ELEMENT = re.compile(r"<(joint|link|collision|limit|origin|axis|geometry|capsule|sphere|parent|child)\b[^>]*?(?:/>|>.*?</\1>)", re.S)
ENTITIES = ('<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa">' + "".join(
    f'<!ENTITY {chr(98 + i)} "{("&" + chr(97 + i) + ";") * 10}">' for i in range(8)) + "]>\n")
ODD_VALUES = [None, "", "abc", [], {}, [1, 2, 3], 1e300, float("nan"), -1, 0, True, "ADD", "add", "remove", 4, 2,
              [[[[[[1]]]]]], {"x": 1}, "x" * 5000, -1e-300]


# -- mutations ------------------------------------------------------------------------------------
def mild_urdf(text: str, r: random.Random) -> str:
    """A URDF changed within what a robot may be (limits, radii, a comment), so that plans run."""
    kind = r.choice(["limit", "radius", "comment"])
    if kind == "limit":
        bound = r.choice(["1.5707963", "3.141592654", "6.283185307", "12.56"])
        return re.sub(r'lower="[^"]*" upper="[^"]*"', f'lower="-{bound}" upper="{bound}"', text, count=r.randint(1, 6))
    if kind == "radius":
        found = list(re.finditer(r'radius="([^"]*)"', text))
        m = r.choice(found)
        return text[: m.start(1)] + r.choice(["0.03", "0.05", "0.07"]) + text[m.end(1):]
    return text.replace("<robot", "<!-- " + "ü" * r.randint(1, 10_000) + " -->\n<robot", 1)


def mutate_urdf(text: str, r: random.Random) -> str:
    """One to three seeded mutations of a URDF text."""
    for _ in range(r.randint(1, 3)):
        kind = r.choice(["number", "number", "limit", "duplicate", "delete", "delete", "rename", "truncate", "entities",
                         "deep", "shape", "type", "big"])
        blocks = list(ELEMENT.finditer(text))
        if kind == "number" and re.search(r'="([^"]*)"', text):
            m = r.choice(list(re.finditer(r'="([^"]*)"', text)))
            text = text[: m.start(1)] + r.choice(URDF_NUMBERS) + text[m.end(1):]
        elif kind == "limit":
            low, high = r.choice(URDF_NUMBERS), r.choice(URDF_NUMBERS)
            text = re.sub(r'lower="[^"]*" upper="[^"]*"', f'lower="{low}" upper="{high}"', text, count=r.randint(1, 6))
        elif kind == "duplicate" and blocks:
            m = r.choice(blocks)
            text = text[: m.end()] + m.group(0) + text[m.end():]
        elif kind == "delete" and blocks:
            m = r.choice(blocks)
            text = text[: m.start()] + text[m.end():]
        elif kind == "rename" and re.search(r'(?:name|link)="([^"]*)"', text):
            found = list(re.finditer(r'(?:name|link)="([^"]*)"', text))
            m = r.choice(found)
            new = r.choice([r.choice(found).group(1), r.choice(ODD_NAMES).replace('"', "&quot;"), "", "j"])
            text = text[: m.start(1)] + new + text[m.end(1):]
        elif kind == "truncate":
            text = text[: r.randrange(max(len(text), 1))]
        elif kind == "entities":
            text = ENTITIES + text.replace('<robot name="', '<robot name="&i;', 1)
        elif kind == "deep":
            depth = r.choice([50, 5000])
            text = text.replace("</link>", "<a>" * depth + "</a>" * depth + "</link>", 1)
        elif kind == "shape":
            shape = r.choice(['<mesh filename="x.stl"/>', '<box size="0.1 0.1 0.1"/>', '<cylinder radius="0.05" length="0.1"/>',
                              '<sphere radius="-1"/>', '<capsule radius="0.05"/>', "", '<sphere radius="0.05"/><sphere radius="0.05"/>'])
            found = list(re.finditer(r"<geometry>.*?</geometry>", text, re.S))
            m = r.choice(found) if found else None
            text = text if m is None else text[: m.start()] + f"<geometry>{shape}</geometry>" + text[m.end():]
        elif kind == "type":
            found = list(re.finditer(r'type="([^"]*)"', text))
            m = r.choice(found) if found else None
            new = r.choice(["prismatic", "continuous", "floating", "fixed", "planar", "", "revolute"])
            text = text if m is None else text[: m.start(1)] + new + text[m.end(1):]
        elif kind == "big":
            text = text.replace("<robot", "<!-- " + "x" * r.choice([900_000, 1_100_000]) + " -->\n<robot", 1)
    return text


def _paths(value, prefix=()):
    """Every key path into nested dicts and lists."""
    yield prefix
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from _paths(item, (*prefix, i))


def mutate_message(data, r: random.Random):
    """A MoveIt message (parsed YAML) with one to three fields set to odd values, deleted or repeated."""
    data = copy.deepcopy(data)
    for _ in range(r.randint(1, 3)):
        paths = [p for p in _paths(data) if p]
        if not paths:
            return data
        path = r.choice(paths)
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        action = r.choice(["set", "set", "set", "delete", "repeat"])
        if action == "set":
            parent[path[-1]] = copy.deepcopy(r.choice(ODD_VALUES))
        elif action == "delete":
            del parent[path[-1]]
        elif isinstance(parent, list):
            parent.insert(path[-1], copy.deepcopy(parent[path[-1]]))
    return data


def write_message(data, path: Path, r: random.Random) -> None:
    text = yaml.safe_dump(data, allow_unicode=True)
    path.write_text(mutate_yaml(text, r) if r.random() < 0.25 else text, encoding="utf-8")


def problem_text(workspace: str, r: random.Random, mild: bool = False) -> str:
    """A problem file in the workspace ``workspace``, mutated: odd values, odd workspaces, the YAML mutations
    (``mild``: at most its joints reordered)."""
    data = {"format": "kgp-problem/1", "name": "p", "workspace": workspace, "start": list(START), "goal": list(GOAL)}
    kind = r.choice(["plain", "joint_names"] if mild else ["plain", "value", "value", "joint_names", "yaml", "yaml"])
    if kind == "value":
        key = r.choice(["name", "workspace", "start", "goal", "format", "extra"])
        data[key] = r.choice(ODD_VALUES + [[0.0] * 5, [0.0] * 7, [4.0, 0, 0, 0, 0, 0], [1e300] * 6])
    elif kind == "joint_names":
        names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
        r.shuffle(names)
        data["joint_names"] = r.choice([names, names[:5], names[:5] + names[:1], ["x"] * 6, names + ["y"]])
    text = yaml.safe_dump(data)
    return mutate_yaml(text, r) if kind == "yaml" else text


# -- outcomes -------------------------------------------------------------------------------------
def accept_robot(workspace_path: Path):
    """What ``workspace check`` accepted: its robot loads here too, within every rule of a robot URDF."""

    def accept(result: dict) -> None:
        from kgp.robot import get_robot
        from kgp.robot.chain import MAX_JOINT_LIMIT_RAD
        from kgp.world.workspace import load_workspace

        workspace = load_workspace(workspace_path)
        robot = get_robot(workspace.robot)
        assert len(set(robot.joint_names)) == 6 and len(set(robot.link_names)) == 8, robot
        assert np.all(np.isfinite(robot.lower_array)) and np.all(robot.lower_array < robot.upper_array)
        assert np.all(np.abs(robot.lower_array) <= MAX_JOINT_LIMIT_RAD) and np.all(np.abs(robot.upper_array) <= MAX_JOINT_LIMIT_RAD)
        assert workspace.name in result["out"]

    return accept


def accept_path(workspace_path, path_json: Path):
    """A reported path avoids every obstacle in its workspace (``workspace_path``: a file, or a callable giving one)."""

    def accept(result: dict) -> None:
        from kgp.collision import CollisionChecker
        from kgp.robot.metrics import densify
        from kgp.world.workspace import load_workspace

        where = workspace_path() if callable(workspace_path) else workspace_path
        waypoints = np.asarray(json.loads(path_json.read_text())["waypoints"], dtype=float)
        with CollisionChecker(load_workspace(where)) as checker:
            dense = densify(waypoints, checker.resolution)
            assert checker.robot.within_limits(dense).all() and all(checker.is_valid(q) for q in dense)

    return accept


def accept_import(out: Path, problem: Path):
    def accept(result: dict) -> None:
        from kgp.robot import get_robot
        from kgp.world.problem import load_problem
        from kgp.world.workspace import load_workspace

        workspace = load_workspace(out)
        posed = load_problem(problem)
        robot = get_robot(workspace.robot)
        assert posed.workspace == workspace and robot.within_limits(posed.start) and robot.within_limits(posed.goal)
        said = "".join(result["out"].split())  # rich wraps long paths
        assert str(out) in said and str(problem) in said

    return accept


# -- the suite ---------------------------------------------------------------------------------------
def test_fuzz_urdfs_scenes_requests_and_problems(tmp_path):
    r = random.Random(SEED + 23)
    cases: list[dict] = []
    inputs: list[Path] = []
    count = max(EXAMPLES // 2, 12)
    for n in range(count):  # robot URDFs: check all, plan through some
        urdf = tmp_path / f"arm{n}.urdf"
        urdf.write_text((mild_urdf if n % 4 == 0 else mutate_urdf)(URDF.read_text(), r))
        workspace = tmp_path / f"robot{n}.yaml"
        workspace.write_text(WORKSPACE_YAML.format(robot=urdf.name))
        inputs += [urdf, workspace]
        cases.append({"id": f"urdf-{n}", "argv": ["workspace", "check", str(workspace), "--samples", "10", "--pairs", "0"],
                      "accept": accept_robot(workspace)})
        if n % 4 == 1:  # the URDF as a MoveIt import's robot
            out, problem = tmp_path / "imported" / f"urdfw{n}.yaml", tmp_path / "imported" / f"urdfp{n}.yaml"
            cases.append({"id": f"urdfimport-{n}", "accept": accept_import(out, problem),
                          "argv": ["workspace", "import", str(SCENE), "--robot", str(urdf), "--base", BASE, "--request",
                                   str(REQUEST), "--out", str(out), "--problem", str(problem)]})
        if n % 4 == 0:
            out = tmp_path / f"urdfpath{n}.json"
            cases.append({"id": f"urdfplan-{n}", "may_fail": True, "accept": accept_path(workspace, out),
                          "argv": ["plan", "-w", str(workspace), "--planner", "rrt", "--start", ",".join(map(str, START)),
                                   "--goal", ",".join(map(str, GOAL)), "--time", "0.3", "--out", str(out)]})

    scene_data, request_data = yaml.safe_load(SCENE.read_text()), yaml.safe_load(REQUEST.read_text())
    for n in range(count):  # MoveIt scenes and requests: import with a problem
        scene, request = tmp_path / f"scene{n}.yaml", tmp_path / f"request{n}.yaml"
        which = r.choice(["scene", "request", "both"])
        write_message(mutate_message(scene_data, r) if which != "request" else scene_data, scene, r)
        write_message(mutate_message(request_data, r) if which != "scene" else request_data, request, r)
        out, problem = tmp_path / "imported" / f"w{n}.yaml", tmp_path / "imported" / f"p{n}.yaml"
        inputs += [scene, request]
        cases.append({"id": f"moveit-{n}", "what": which, "accept": accept_import(out, problem),
                      "argv": ["workspace", "import", str(scene), "--robot", "ur5", "--base", BASE, "--request", str(request),
                               "--out", str(out), "--problem", str(problem)]})

    shutil.copy(SHIPPED / "train" / "ws01.yaml", tmp_path / "ws01.yaml")
    os.mkfifo(tmp_path / "pipe.yaml")
    (tmp_path / "folder.yaml").mkdir()
    targets = ["ws01.yaml"] * 6 + ["/dev/zero", "pipe.yaml", "folder.yaml", "missing.yaml", "arm0.urdf", "../ws01.yaml"]
    for n in range(count):  # problem files: plan all, bench some
        folder = tmp_path / f"problems{n}"
        folder.mkdir()
        shutil.copy(tmp_path / "ws01.yaml", folder / "ws01.yaml")
        target = "ws01.yaml" if n % 4 == 0 else r.choice(targets)
        target = target if target.startswith(("/", "../", "ws01")) else f"../{target}"
        problem = folder / "p.yaml"
        problem.write_text(problem_text(target, r, mild=n % 4 == 0), encoding="utf-8")
        inputs.append(problem)
        out = tmp_path / f"problempath{n}.json"

        def where(problem=problem):
            from kgp.world.problem import load_problem

            return load_problem(problem).workspace_path

        cases.append({"id": f"problem-{n}", "what": target, "may_fail": True, "accept": accept_path(where, out),
                      "argv": ["plan", "--problem", str(problem), "--planner", "rrt", "--time", "0.3", "--out", str(out)]})
        if n % 4 == 0:
            bench = tmp_path / f"bench{n}"
            cases.append({"id": f"bench-{n}", "what": target, "accept": lambda result, bench=bench: (bench / "runs.csv").stat().st_size > 0,
                          "argv": ["bench", "--problems", str(folder), "--planners", "none", "--against", "rrt",
                                   "--max-time", "0.2", "--jobs", "1", "--out", str(bench)]})

    warm = tmp_path / "warm.json"  # imports and kernels loaded before the first timed case
    cases.insert(0, {"id": "warm-0", "accept": lambda result: None, "may_fail": True,
                     "argv": ["plan", "-w", str(tmp_path / "ws01.yaml"), "--planner", "rrt", "--time", "0.3", "--out", str(warm)]})
    before = digest(inputs)
    results = run_driver([{k: v for k, v in c.items() if k in ("id", "argv")} for c in cases], tmp_path)
    assert digest(inputs) == before, "a command changed its input file"
    baseline = results["warm-0"]["peak_mib"]
    for case in cases[1:]:
        check(results[case["id"]], case, TIME_BOUND_S)
    peak = max(row["peak_mib"] for row in results.values())
    assert peak - baseline < MEMORY_GROWTH_MIB, (baseline, peak)
    kinds = sorted({c["id"].split("-")[0] for c in cases[1:]})
    print("fuzz inputs:", "; ".join(f"{k}: " + ", ".join(
        f"exit {code} x{sum(1 for c in cases if c['id'].split('-')[0] == k and results[c['id']]['code'] == code)}" for code in (0, 1, 2))
        for k in kinds), f"; slowest {max(r['seconds'] for r in list(results.values())[1:]):.1f} s; peak {peak:.0f} MiB "
        f"({baseline:.0f} after the warm-up)")
    outcomes = [results[c["id"]]["code"] for c in cases[1:]]
    assert outcomes.count(2) >= len(outcomes) // 4 and outcomes.count(0) >= 3  # the mutations reach both outcomes
