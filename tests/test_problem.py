"""Problem files (kgp-problem/1): loading, the one-line refusals, and `kgp plan --problem` end to end."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from kgp.collision import CollisionChecker
from kgp.errors import ConfigurationError, ProblemError
from kgp.planner.pathfile import read_path
from kgp.planner.queries import random_query
from kgp.robot import get_robot
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.world.problem import Problem, load_problem, problem_files, save_problem
from kgp.world.workspace import Box, Workspace, save_workspace

#: A configuration of the UR5 inside the pillar of :func:`cell` (its forearm through it).
IN_THE_PILLAR = [3.1, -0.9, 0.9, -1.5, -1.5, 0.0]
#: Free configurations of the UR5 in :func:`cell` (the arm upright, turned).
UPRIGHT, TURNED = [0.0, -1.57, 0.0, -1.57, 0.0, 0.0], [1.0, -1.57, 0.0, -1.57, 0.0, 0.0]


def cell() -> Workspace:
    return Workspace("pcell", robot="ur5", obstacles=(
        Box("table", (0.0, 0.0, -0.05), (1.6, 1.6, 0.1)),
        Box("pillar", (0.45, 0.0, 0.35), (0.12, 0.12, 0.7)),
    ))


@pytest.fixture(scope="module")
def query():
    with CollisionChecker(cell()) as checker:
        rng = np.random.default_rng(5)
        return random_query(checker, rng, roadmap=Roadmap(checker, RoadmapConfig(nodes=300, seed=2)))


def write(folder, file="p", **fields):
    data = {"format": "kgp-problem/1", "name": file, "workspace": "cells/pcell.yaml",
            "start": UPRIGHT, "goal": TURNED}
    data.update(fields)
    data = {k: v for k, v in data.items() if v is not None}
    path = folder / f"{file}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture()
def folder(tmp_path):
    (tmp_path / "cells").mkdir()
    save_workspace(cell(), tmp_path / "cells" / "pcell.yaml")
    return tmp_path


def test_a_problem_loads_relative_to_its_file_and_reads_joints_by_name(folder):
    path = write(folder, start=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    problem = load_problem(path)
    assert problem.workspace.name == "pcell" and problem.workspace.robot == "ur5"
    assert np.array_equal(problem.start, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    names = list(get_robot("ur5").joint_names)
    shuffled = [names[i] for i in (5, 3, 1, 0, 2, 4)]
    by_name = load_problem(write(folder, "named", joint_names=shuffled, start=[0.6, 0.4, 0.2, 0.1, 0.3, 0.5]))
    assert np.array_equal(by_name.start, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])


def test_save_and_load_round_trip(folder, tmp_path):
    problem = load_problem(write(folder, start=[0.1, -0.2, 0.3, -0.4, 0.5, -0.6]))
    (tmp_path / "elsewhere").mkdir()
    target = tmp_path / "elsewhere" / "copy.yaml"
    save_problem(problem, target)
    assert "workspace: ../cells/pcell.yaml" in target.read_text()
    again = load_problem(target)
    assert np.array_equal(again.start, problem.start) and np.array_equal(again.goal, problem.goal)
    assert again.workspace.to_yaml() == problem.workspace.to_yaml()


@pytest.mark.parametrize(("fields", "needle"), [
    ({"start": [0.0] * 5}, "start must have 6 joint angles"),
    ({"goal": [0.0, 0.0, 0.0, 0.0, 0.0, ".nan"]}, "goal must be a list of 6 joint angles"),
    ({"goal": [0.0, 0.0, 0.0, 0.0, 0.0, float("inf")]}, "goal must hold finite joint angles"),
    ({"start": [4.0, 0.0, 0.0, 0.0, 0.0, 0.0]}, "start is outside the joint limits at shoulder_pan_joint"),
    ({"start": "0,0,0,0,0,0"}, "start must be a list of 6 joint angles"),
    ({"workspace": "cells/none.yaml"}, "no such workspace file"),
    ({"workspace": None}, "missing key(s) workspace"),
    ({"format": "kgp-problem/2"}, "format must be 'kgp-problem/1'"),
    ({"speed": 3}, "unknown key(s) speed"),
    ({"two\nlines": 3}, "unknown key(s) 'two\\nlines'"),
    ({"name": "a/b"}, "the problem name must be"),
    ({"joint_names": ["a", "b", "c", "d", "e", "f"]}, "joint_names lacks shoulder_pan_joint"),
    ({"joint_names": ["shoulder_pan_joint"] * 6}, "names a joint twice"),
])
def test_a_bad_problem_is_refused_in_one_line_naming_file_and_field(folder, fields, needle):
    path = write(folder, **fields)
    with pytest.raises(ProblemError) as caught:
        load_problem(path)
    message = str(caught.value)
    assert message.startswith(str(path)) and needle in message and "\n" not in message


def test_a_start_in_collision_loads_but_is_named_by_check_free(folder):
    problem = load_problem(write(folder, start=IN_THE_PILLAR))
    with CollisionChecker(problem.workspace) as checker, pytest.raises(ConfigurationError) as caught:
        problem.check_free(checker, "p.yaml")
    assert "p.yaml: the start of problem 'p' is in collision" in str(caught.value) and "pillar" in str(caught.value)


def test_problem_files_skips_workspace_files(folder):
    write(folder, "b")
    write(folder, "a")
    save_workspace(cell(), folder / "w.yaml")
    assert [p.name for p in problem_files(folder)] == ["a.yaml", "b.yaml"]
    with pytest.raises(ProblemError, match="no \\*.yaml problem files"):
        problem_files(folder / "cells")


def test_the_value_validates_too():
    with pytest.raises(ProblemError, match="goal must have 6 joint values"):
        Problem("p", cell(), np.zeros(6), np.zeros(5))


def test_kgp_plan_problem_plans_and_the_path_is_valid(folder, query, capsys):
    from kgp.cli import _run

    path = write(folder, start=query[0].tolist(), goal=query[1].tolist())
    out = folder / "path.json"
    assert _run(["plan", "--problem", str(path), "--planner", "rrtconnect", "--time", "5", "--out", str(out)]) == 0
    document = read_path(out)
    assert document["success"] and document["workspace"] == "pcell"
    assert np.array_equal(document["start"], query[0]) and np.array_equal(document["goal"], query[1])
    with CollisionChecker(cell()) as checker:
        assert checker.is_path_valid(document["waypoints"])
    capsys.readouterr()
    collides = write(folder, "bad", start=IN_THE_PILLAR)
    assert _run(["plan", "--problem", str(collides), "--planner", "rrtconnect"]) == 2
    err = capsys.readouterr().err
    assert "the start of problem 'bad' is in collision" in err and "pillar" in err
    assert _run(["plan", "--problem", str(path), "--start", "0,0,0,0,0,0"]) == 2
    assert "drop --start" in capsys.readouterr().err
