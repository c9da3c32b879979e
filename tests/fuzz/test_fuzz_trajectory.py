"""Fuzzing ``kgp trajectory`` (issue 23): damaged path files and odd timing options; and pose goals.

Seeded mutations of a path file that ``kgp plan --out`` wrote (its waypoints reshaped,
ragged, out of the joint limits, through an obstacle, a zigzag of hundreds of stops,
microradian segments; its keys deleted or of another type; its workspace, workspace file
and robot changed; the text truncated, its bytes flipped, nested deep) are fed to
``kgp trajectory`` with random ``--rate``, ``--velocity-scale``, ``--acceleration-scale``,
``--jerk``, ``-w``, ``--unchecked`` and output formats; and odd ``--goal-pose`` values to
``kgp plan``. Every run ends in

- exit 0 with a correct result: the file written holds a trajectory from the path's first
  waypoint to its last, every sample on the path (1e-9 rad) and within the limits the
  options asked for (the jerk too), the waypoints within the joint limits, the path
  collision-free in ws01 unless ``--unchecked``, and the file saying which; a plan's path
  avoids every obstacle and ends at the pose; or
- exit 2 with one line (exit 1 only for a plan that found no path, said in its table);

never a traceback or an internal error, within :data:`TIME_BOUND_S` per run and
:data:`MEMORY_GROWTH_MIB` over the driver's own memory, every input file unchanged.
``KGP_FUZZ_EXAMPLES`` and ``KGP_FUZZ_SEED`` scale and seed the cases as in :mod:`test_fuzz`.
"""

from __future__ import annotations

import copy
import json
import random
import re
import shutil
from pathlib import Path

import numpy as np
from test_fuzz import EXAMPLES, SEED, check, digest, run_driver

from conftest import SHIPPED

#: Bound of every run [s], and of the driver's peak memory over what it held after the warm-up [MiB].
TIME_BOUND_S = 15.0  # a hang guard, not a timing: 5 s failed once (5.06 s) on the 2 cores at load ~4
MEMORY_GROWTH_MIB = 500.0
WS01 = SHIPPED / "train" / "ws01.yaml"
START, GOAL = [-1.0, -1.2, 1.0, -1.4, -1.57, 0.0], [1.0, -1.2, 1.0, -1.4, -1.57, 0.0]

RATES = ["500", "250", "125", "100", "1000", "10000", "1", "300", "0.5", "1e5", "nan", "-1", "1e-300", "2000", "499.9"]
SCALES = ["1", "0.5", "0.1", "0.01", "1e-3", "1e-9", "1e-300", "5e-324", "0", "1.5", "-0.5", "nan", "0.999999"]
JERKS = ["100", "1000", "1e4", "5000", "1", "0.01", "1e-300", "1e300", "0", "-1", "nan", "2.5e3"]
MILD = {"--rate": ["500", "250", "125", "1000", "2000"], "--velocity-scale": ["1", "0.5", "0.1", "0.999999"],
        "--acceleration-scale": ["1", "0.5", "0.1", "0.3"], "--jerk": ["100", "1000", "1e4", "5000", "1e300"]}
ODD_JOINTS = [None, "x", True, 10.0, 4.0, -3.2, 3.1416, np.pi, -np.pi, 1e308, [], {}, 0, "1e400", "NaN"]
ODD_POSE_NUMBERS = ["1e300", "-1e20", "nan", "inf", "7", "6.28", "6.2832", "100", "100.1", "1e-300", "0", "-0.4", "", "a",
                    "3.14159", "1e5"]


# -- mutations ------------------------------------------------------------------------------------
def mutate_document(document: dict, r: random.Random, blocked: list) -> dict:
    """One or two seeded changes of a path document (a deep copy)."""
    document = copy.deepcopy(document)
    for _ in range(r.randint(1, 2)):
        kind = r.choice(["shape", "shape", "ragged", "value", "value", "delete", "type", "workspace", "file", "robot", "micro",
                         "zigzag", "through", "failed", "fine", "fine"])
        rows = document.get("waypoints") if isinstance(document.get("waypoints"), list) else [list(START)]
        if kind == "shape":
            try:
                table = np.asarray(rows, dtype=float).reshape(len(rows), -1)
            except (TypeError, ValueError):  # already ragged or odd: a plain table to reshape
                table = np.zeros((2, 6))
            flat = table.ravel()
            document["waypoints"] = r.choice([
                lambda: flat[: flat.size // 7 * 7].reshape(-1, 7).tolist(), lambda: flat[:12].reshape(2, -1).tolist() if flat.size >= 12 else [],  # noqa: B023 - called at once, in this iteration
                lambda: flat.tolist(), lambda: [[list(row)] for row in table.tolist()], lambda: table.T.tolist(),  # noqa: B023 - called at once, in this iteration
                lambda: [], lambda: [[]], lambda: {"a": rows}, lambda: 7, lambda: "waypoints"])()  # noqa: B023 - called at once, in this iteration
        elif kind == "ragged" and rows and all(isinstance(row, list) for row in rows):
            i = r.randrange(len(rows))
            rows[i] = list(rows[i])[:-1] if r.random() < 0.5 else list(rows[i]) + [0.0]
        elif kind == "value" and rows and all(isinstance(row, list) and row for row in rows):
            i, j = r.randrange(len(rows)), r.randrange(len(rows[0]))
            rows[i] = list(rows[i])
            rows[i][min(j, len(rows[i]) - 1)] = r.choice(ODD_JOINTS)
        elif kind == "delete":
            document.pop(r.choice(["waypoints", "success", "status", "workspace", "workspace_file", "robot", "format"]), None)
        elif kind == "type":
            document[r.choice(["success", "status", "workspace", "planner", "robot", "workspace_file"])] = r.choice(
                [None, 7, "yes", [], {}, True, "", "x" * 500, 1e400])
        elif kind == "workspace":
            document["workspace"] = r.choice(["nowhere", "ws02", "../ws01", "", "a" * 100, "ws01\n", "cell", "ws01"])
        elif kind == "file":
            document["workspace_file"] = r.choice(["missing.yaml", "cells/ws01.yaml", "/dev/zero", "cells", "../x.yaml",
                                                   "cells/ws02.yaml", "cells/pipe.yaml", None])
        elif kind == "robot":
            document["robot"] = r.choice(["ur5", "panda", "x.urdf", "/dev/zero.urdf", "ur5e", ""])
        elif kind == "micro" and rows:
            base = np.asarray(START)
            document["waypoints"] = [list(START)] + [(base + r.choice([1e-12, 1e-9, 1e-7, 3e-6, 1e-5]) * (k + 1)).tolist()
                                                     for k in range(r.randint(1, 6))]
        elif kind == "zigzag":
            base = np.asarray(START)
            count = r.choice([3, 40, 400, 2000, 10_001])
            document["waypoints"] = [(base + (r.choice([0.3, 1e-4, 2.0]) if k % 2 else 0.0)).tolist() for k in range(count)]
        elif kind == "through":
            document["waypoints"] = [list(q) for q in blocked]
        elif kind == "failed":
            document["success"], document["status"] = False, "failed"
    return document


def mutate_text(text: str, r: random.Random) -> str:
    kind = r.choice(["none"] * 6 + ["truncate", "flip", "deep", "token", "duplicate"])
    if kind == "truncate":
        return text[: r.randrange(max(len(text), 1))]
    if kind == "flip" and text:
        data = bytearray(text.encode())
        for _ in range(r.randint(1, 10)):
            data[r.randrange(len(data))] = r.randrange(256)
        return data.decode("utf-8", errors="replace") if r.random() < 0.5 else data.decode("latin-1")
    if kind == "deep":
        return text.replace('"waypoints": [', '"waypoints": ' + "[" * 20_000 + "[", 1).replace("]]", "]]" + "]" * 20_000, 1)
    if kind == "token":
        found = list(re.finditer(r"-?\d+\.\d+", text))
        if found:
            m = r.choice(found)
            return text[: m.start()] + r.choice(["NaN", "Infinity", "-Infinity", "1e400", "1" + "0" * 400]) + text[m.end():]
    if kind == "duplicate":
        return text.replace('"success": true', '"success": true, "success": false', 1)
    return text


def options(r: random.Random, mild: bool = False) -> dict:
    """Timing options: every value odd half the time (unless ``mild``), else only values a user would give."""
    mild = mild or r.random() < 0.5
    chosen = {}
    for flag, values, p in (("--rate", RATES, 0.5), ("--velocity-scale", SCALES, 0.4), ("--acceleration-scale", SCALES, 0.4),
                            ("--jerk", JERKS, 0.4)):
        if r.random() < p:
            chosen[flag] = r.choice(MILD[flag] if mild else values)
    return chosen


# -- outcomes -------------------------------------------------------------------------------------
def read_samples(out: Path, fmt: str):
    """(q, dq or None, ddq or None, the file's text or document) of a written trajectory."""
    from kgp.trajectory.export import read_trajectory_csv

    if fmt == "csv":
        table = read_trajectory_csv(out)
        return table[:, 1:7], table[:, 7:13], table[:, 13:], out.read_text().split("\n", 1)[0]
    if fmt == "json":
        document = json.loads(out.read_text())
        points = document["points"]
        return tuple(np.array([p[key] for p in points]) for key in ("positions", "velocities", "accelerations")) + (document,)
    text = out.read_text()
    q = [[float(x) for x in m.group(1).split(",")] for m in re.finditer(r"servoj\(\[([^\]]*)\]", text)]
    return np.array(q), None, None, text


def accept_trajectory(source: Path, out: Path, fmt: str, chosen: dict, unchecked: bool):
    def accept(result: dict) -> None:
        from kgp.collision import CollisionChecker
        from kgp.robot import UR5E
        from kgp.robot.metrics import densify
        from kgp.trajectory import Limits, distance_to_polyline
        from kgp.world.workspace import load_workspace

        waypoints = np.asarray(json.loads(source.read_text())["waypoints"], dtype=float)
        assert waypoints.ndim == 2 and waypoints.shape[1] == 6 and UR5E.within_limits(waypoints).all()
        q, dq, ddq, marks = read_samples(out, fmt)
        exact = 1e-12 if fmt == "script" else 0.0  # URScript writes 12 decimals
        assert np.abs(q[0] - waypoints[0]).max() <= exact and np.abs(q[-1] - waypoints[-1]).max() <= exact
        assert distance_to_polyline(q, waypoints).max() <= 1e-9
        jerk = float(chosen["--jerk"]) if "--jerk" in chosen else None
        limits = Limits.ur5e(float(chosen.get("--velocity-scale", 1)), float(chosen.get("--acceleration-scale", 1)), jerk)
        if dq is not None:
            rate = float(chosen.get("--rate", 500))
            assert np.all(np.abs(dq) <= limits.velocity_array * (1 + 1e-9)) and np.all(np.abs(ddq) <= limits.acceleration_array * (1 + 1e-9))
            if jerk is not None and len(ddq) > 1:
                assert np.abs(np.diff(ddq, axis=0)).max() * rate <= jerk * (1 + 1e-6) + 1e-6
        if fmt == "json":
            said = marks["kgp"]["checked"]["collisions"]
        else:
            named = re.search(r"collision-checked in workspace '([\w.-]+)'", marks)
            table = re.search(r"collisions in ([\w.-]+)", result["out"])  # a checked CSV says nothing; the summary does
            said = None if "NOT collision-checked" in marks else (named or table).group(1)
        assert (said is None) == unchecked, (said, unchecked)
        if not unchecked:  # checked where the file says, a shipped layout (the copies under cells/ are alike)
            with CollisionChecker(load_workspace(SHIPPED / "train" / f"{said}.yaml")) as checker:
                assert all(checker.is_valid(x) for x in densify(waypoints, checker.resolution))

    return accept


def accept_pose_plan(out: Path, pose: str):
    def accept(result: dict) -> None:
        from kgp.collision import CollisionChecker
        from kgp.robot import UR5E
        from kgp.robot.ik import Pose, fk, pose_error
        from kgp.robot.metrics import densify
        from kgp.world.workspace import load_workspace

        waypoints = np.asarray(json.loads(out.read_text())["waypoints"], dtype=float)
        with CollisionChecker(load_workspace(WS01)) as checker:
            assert all(checker.is_valid(x) for x in densify(waypoints, checker.resolution))
        position, angle = pose_error(fk(waypoints[-1], UR5E), Pose.from_text(pose).matrix())
        assert position <= 1e-4 and angle <= 1e-3, (position, angle)

    return accept


# -- the suite ---------------------------------------------------------------------------------------
def blocked_segment() -> list:
    from kgp.collision import CollisionChecker
    from kgp.world.workspace import load_workspace

    rng = np.random.default_rng(4)
    with CollisionChecker(load_workspace(WS01)) as checker:
        while True:
            ends = checker.robot.sample(rng, 2)
            if checker.is_valid(ends[0]) and checker.is_valid(ends[1]) and checker.first_invalid_segment(ends) is not None:
                return ends.tolist()


def test_fuzz_path_files_trajectory_options_and_pose_goals(tmp_path):
    import os

    from kgp.cli import _run

    cells = tmp_path / "cells"
    cells.mkdir()
    shutil.copy(WS01, cells / "ws01.yaml")
    shutil.copy(SHIPPED / "train" / "ws02.yaml", cells / "ws02.yaml")
    os.mkfifo(cells / "pipe.yaml")
    base = tmp_path / "base.json"
    assert _run(["plan", "-w", str(cells / "ws01.yaml"), "--planner", "rrtconnect", "--seed", "1", "--out", str(base)]) == 0
    document = json.loads(base.read_text())
    blocked = blocked_segment()
    r = random.Random(SEED + 230)
    cases: list[dict] = []
    inputs: list[Path] = [base, cells / "ws01.yaml"]
    for n in range(max(EXAMPLES, 12)):  # damaged path files, odd options; every fourth the path as planned, mild options
        source = tmp_path / f"path{n}.json"
        clean = n % 4 == 0
        text = json.dumps(document if clean else mutate_document(document, r, blocked), indent=r.choice([None, 1]))
        source.write_text(text if clean else mutate_text(text, r), encoding="utf-8", errors="replace")
        inputs.append(source)
        fmt = r.choice(["csv", "json", "script"])
        out = tmp_path / "out" / f"t{n}.{fmt}"
        chosen = options(r, mild=clean)
        flags = [x for pair in chosen.items() for x in pair]
        unchecked = r.random() < 0.3
        given = r.choice([None, None, str(cells / "ws01.yaml")] if clean else [None] * 6 + [
            str(cells / "ws01.yaml"), str(cells / "ws02.yaml"), str(cells / "pipe.yaml"), "/dev/zero", str(tmp_path / "missing.yaml")])
        argv = ["trajectory", str(source), "--out", str(out), *flags, *(["--unchecked"] if unchecked else []),
                *(["-w", given] if given else [])]
        cases.append({"id": f"trajectory-{n}", "what": " ".join(argv[3:]), "argv": argv,
                      "accept": accept_trajectory(source, out, fmt, chosen, unchecked)})
    for n in range(max(EXAMPLES // 4, 4)):  # pose goals: odd numbers, odd counts
        numbers = ["0.4", "0.3", "0.4", "3.1416", "0", "0"]
        for _ in range(r.randint(0, 2)):
            numbers[r.randrange(6)] = r.choice(ODD_POSE_NUMBERS)
        if r.random() < 0.15:
            numbers = numbers[: r.choice([5, 7])] if r.random() < 0.5 else numbers + ["0"]
        pose = ",".join(numbers)
        out = tmp_path / f"posed{n}.json"
        cases.append({"id": f"pose-{n}", "what": pose, "may_fail": True, "accept": accept_pose_plan(out, pose),
                      "argv": ["plan", "-w", str(WS01), "--planner", "rrtconnect", "--time", "0.3", "--start", ",".join(map(str, START)),
                               "--goal-pose", pose, "--out", str(out)]})
    # imports and kernels loaded before the first timed case: a plan, a trajectory
    cases[:0] = [{"id": "warm-0", "argv": ["plan", "-w", str(WS01), "--planner", "rrtconnect", "--time", "0.3", "--start", ",".join(map(str, START)),
                                          "--goal-pose", "0.4,0.3,0.4,3.1416,0,0", "--out", str(tmp_path / "warm.json")]},
                 {"id": "warm-1", "argv": ["trajectory", str(base), "--out", str(tmp_path / "warm.csv")]}]
    before = digest(inputs)
    results = run_driver([{k: v for k, v in c.items() if k in ("id", "argv")} for c in cases], tmp_path)
    assert digest(inputs) == before, "a command changed its input file"
    for case in cases[2:]:
        check(results[case["id"]], case, TIME_BOUND_S)
    baseline = results["warm-1"]["peak_mib"]
    peak = max(row["peak_mib"] for row in results.values())
    assert peak - baseline < MEMORY_GROWTH_MIB, (baseline, peak)
    kinds = sorted({c["id"].split("-")[0] for c in cases[2:]})
    print("fuzz trajectory:", "; ".join(f"{k}: " + ", ".join(
        f"exit {code} x{sum(1 for c in cases if c['id'].split('-')[0] == k and results[c['id']]['code'] == code)}" for code in (0, 1, 2))
        for k in kinds), f"; slowest {max(results[c['id']]['seconds'] for c in cases[2:]):.1f} s; peak {peak:.0f} MiB "
        f"({baseline:.0f} after the warm-up)")
    slowest = max(cases[2:], key=lambda c: results[c["id"]]["seconds"])
    print("slowest:", slowest["id"], slowest.get("what", "")[:200])
    outcomes = [results[c["id"]]["code"] for c in cases if c["id"].startswith("trajectory")]
    assert outcomes.count(0) >= 3 and outcomes.count(2) >= len(outcomes) // 4  # the mutations reach both outcomes
