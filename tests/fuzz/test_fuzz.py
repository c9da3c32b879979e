"""Fuzzing every reading command with damaged copies of kgp's own files (issue 16).

Seeded mutations of the shipped workspace YAMLs, of a small oracle dataset made
here and of the shipped checkpoints (truncation, flipped bytes, swapped dtypes,
NaN / inf / huge / negative values, anchors and aliases, duplicate keys, odd
names) are fed to ``kgp workspace check``, ``kgp oracle info``, ``kgp plan``,
``kgp train --epochs 1`` and ``kgp bench`` (tiny). Every run must end in

- exit 0 with the output it promises (a path that the checker accepts, a run
  folder with finite losses, a report), or
- exit 2 with exactly one line on stderr, ``kgp: error: ...``, of at most 400
  characters (plan may also end in exit 1 when it finds no path, saying so);

within a time bound per run and a memory bound for all of them, and with every
input file byte for byte as it was. The cases run in one driver subprocess
(:mod:`_driver`), so a native crash names its case instead of killing pytest;
a few more run as ``python -m kgp`` to see the exit code and stderr as a user does.

The default is quick (about 40 workspace cases and proportionally fewer of the
others; well under a minute here). ``KGP_FUZZ_EXAMPLES=2000`` runs a long
campaign; ``KGP_FUZZ_SEED`` picks another seed.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import random
import re
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import SHIPPED
from kgp.errors import WorkspaceError
from kgp.world.obstacles import MAX_ANGLE_RAD, MAX_COORDINATE_M, SIZE_RANGE_M
from kgp.world.workspace import Workspace, load_workspace
from learning_data import make_dataset

EXAMPLES = int(os.environ.get("KGP_FUZZ_EXAMPLES", "40"))
SEED = int(os.environ.get("KGP_FUZZ_SEED", "16"))
#: Bounds every run must keep [s] and that all runs together keep [MiB of peak resident memory].
TIME_BOUND_S = 30.0
MEMORY_BOUND_MIB = 3000.0
DRIVER = Path(__file__).with_name("_driver.py")
WORKSPACE_FILES = sorted(SHIPPED.rglob("*.yaml"))
START, GOAL = "-1.0,-1.2,1.0,-1.4,-1.57,0", "1.0,-1.2,1.0,-1.4,-1.57,0"

ODD_NAMES = ["cell/a", ".", "..", "x" * 65, "''", "a b", '"tab\\there"', "ü", "-rf", "~", "null", "[1, 2]", "{a: 1}", "7",
             '"' + "y" * 5000 + '"', "!!binary aGVsbG8=", "!!python/object:os.system ls"]
ODD_NUMBERS = [".nan", ".inf", "-.inf", "1e308", "-1e308", "1.0e+999", "1" + "0" * 400, "-5", "0", "1e-300", "100.0", "-100",
               "100.0001", "1e5", "0x7fffffffffffffff", "-0.0", "true", "null", "'0.5'", "[0.1, 0.2]"]
BOMB = ("\n  a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n  b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]"
        "\n  c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\n  d: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]"
        "\n  e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]\n  f: &f [*e, *e, *e, *e, *e, *e, *e, *e, *e]"
        "\n  g: &g [*f, *f, *f, *f, *f, *f, *f, *f, *f]\n  h: &h [*g, *g, *g, *g, *g, *g, *g, *g, *g]\n")
#: Values a workspace may hold, some at the very limits: mutations the loader accepts, so that plans run.
MILD_NUMBERS = ["0.001", "99.9", "-99.9", "100", "0.5", "3.14", "-10", "10", "1.0e-3", "0.25", "2", "-0.3"]
NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[+-]?\d+)?(?![\w.])")


# -- mutations ------------------------------------------------------------------------------------
def mutate_yaml(text: str, r: random.Random) -> str:
    """One to three seeded mutations of a workspace YAML text."""
    for _ in range(r.randint(1, 3)):
        lines = text.split("\n")
        kind = r.choice(["truncate", "number", "number", "name", "alias", "bomb", "duplicate", "delete", "type", "deep",
                         "boxes", "tab", "unicode"])
        if kind == "truncate":
            text = text[: r.randrange(max(len(text), 1))]
        elif kind == "number":
            found = list(NUMBER.finditer(text))
            if found:
                m = r.choice(found)
                text = text[: m.start()] + r.choice(ODD_NUMBERS) + text[m.end():]
        elif kind == "name":
            spots = [i for i, line in enumerate(lines) if "name:" in line]
            if spots:
                i = r.choice(spots)
                lines[i] = lines[i].split("name:")[0] + "name: " + r.choice(ODD_NAMES)
                text = "\n".join(lines)
        elif kind == "alias":
            text = text.replace("center: [", "center: &c [", 1)
            text = re.sub(r"size: \[[^\]]*\]", "size: *c", text, count=1) if "&c" in text else text
        elif kind == "bomb":
            spots = [i for i, line in enumerate(lines) if line.strip().startswith(("name:", "- name:", "center:"))]
            if spots:
                i = r.choice(spots)
                lines[i] = lines[i].split(":")[0] + ":" + BOMB.replace("\n", "\n" + " " * (len(lines[i]) - len(lines[i].lstrip()) + 2))
                text = "\n".join(lines)
        elif kind == "duplicate" and lines:
            i = r.randrange(len(lines))
            lines.insert(i, lines[i])
            text = "\n".join(lines)
        elif kind == "delete" and lines:
            del lines[r.randrange(len(lines))]
            text = "\n".join(lines)
        elif kind == "type":
            lists = list(re.finditer(r"\[[^\[\]]*\]", text))
            if lists:
                m = r.choice(lists)
                text = text[: m.start()] + r.choice(["{x: 1}", '"abc"', "[1, 2]", "[[1, 2, 3]]", "[]", "7", "[1, 2, 3, 4]"]) + text[m.end():]
        elif kind == "deep":
            text = text.replace("robot: ur5e", "robot: " + "[" * 300 + "]" * 300, 1)
        elif kind == "boxes":
            count = r.choice([200, 257, 5000])
            text = text.rstrip("\n") + "\n" + "\n".join(
                f"- {{name: f{i}, center: [{-5 - i % 40 * 0.1:.1f}, {i // 40 * 0.1:.1f}, 0.5], size: [0.05, 0.05, 0.05]}}"
                for i in range(count)) + "\n" if "obstacles:" in text and text.rstrip().endswith("]") else text
        elif kind == "tab":
            text = text.replace("  ", "\t", 1)
        elif kind == "unicode":
            i = r.randrange(max(len(text), 1))
            text = text[:i] + r.choice(["\u0000", "\ufeff", "\u202e", "é", "\x85"]) + text[i:]
    return text


def flip_bytes(data: bytes, r: random.Random) -> bytes:
    if not data:
        return data
    if r.random() < 0.3:
        return data[: r.randrange(len(data))]
    out = bytearray(data)
    for _ in range(r.randint(1, 40)):
        out[r.randrange(len(out))] = r.randrange(256)
    return bytes(out)


def mutate_dataset(source: Path, target: Path, r: random.Random) -> None:
    """A damaged copy of an oracle file: bytes, a dataset's values / dtype / shape, an attribute, or a workspace's YAML."""
    kind = r.choice(["bytes", "values", "values", "dtype", "shape", "attr", "yaml", "delete"])
    if kind == "bytes":
        target.write_bytes(flip_bytes(source.read_bytes(), r))
        return
    shutil.copy(source, target)
    with h5py.File(target, "r+") as f:
        keys = [f"problems/{k}" for k in f["problems"]] + [f"paths/{k}" for k in f["paths"]]
        key = r.choice(keys)
        old = f[key][()]
        if kind == "values" and old.dtype.kind in "fiu" and old.size:
            new = old.astype(float).copy()
            flat = new.reshape(-1)
            flat[r.randrange(flat.size)] = r.choice([np.nan, np.inf, -np.inf, 1e308, -1.0, -1e9, 4.0, 2**62])
            new = new.astype(old.dtype) if old.dtype.kind in "iu" and np.all(np.isfinite(new)) and np.all(np.abs(new) < 2**62) else new
        elif kind == "values" and old.size:
            new = np.array([r.choice([b"solved", b"test", b"", b"x" * 300, b"ws99"]) for _ in range(len(old))], dtype=object)
        elif kind == "dtype":
            new = r.choice([lambda a: a.astype(np.float32) if a.dtype.kind in "fiu" else a, lambda a: np.asarray(a, dtype="S8"),
                            lambda a: a.astype(np.int8) if a.dtype.kind in "fiu" and np.all(np.isfinite(a)) else np.zeros(a.shape, np.int8),
                            lambda a: np.ones(a.shape, dtype=bool)])(old)
        elif kind == "shape":
            new = r.choice([lambda a: a.reshape(-1), lambda a: a[:-1], lambda a: np.concatenate([a, a]), lambda a: a[..., :1],
                            lambda a: np.asarray(a[:1] if len(a) else a), lambda a: np.float64(1.0)])(old)
        elif kind == "attr":
            name = r.choice(["format", "time_limit_s", "seed", "robot", "resolution_rad", "planner", "simplify"])
            f.attrs[name] = r.choice([np.nan, -1, 2**63 - 1, "abc", 0.0, 1e-300, "panda", np.int64(-5), b"\xff\xfe"])
            return
        elif kind == "yaml":
            group = f["workspaces"][r.choice(list(f["workspaces"]))]
            group.attrs["yaml"] = mutate_yaml(str(group.attrs["yaml"]), r).replace("\0", "")  # HDF5 strings hold no NUL
            return
        else:
            del f[key]
            return
        del f[key]
        if isinstance(new, np.ndarray) and new.dtype == object:
            f.create_dataset(key, data=new, dtype=h5py.string_dtype())
        else:
            f.create_dataset(key, data=new)


def mutate_checkpoint(source: Path, target: Path, r: random.Random) -> None:
    """A damaged copy of a checkpoint: bytes, or the dict's config / weights / tags, saved again."""
    import torch

    kind = r.choice(["bytes", "bytes", "config", "config", "weights", "tags", "pickle"])
    if kind == "bytes":
        target.write_bytes(flip_bytes(source.read_bytes(), r))
        return
    data = torch.load(source, map_location="cpu", weights_only=True)
    if kind == "config":
        change = r.choice([
            lambda c: [1, 2], lambda c: None, lambda c: {**c, "hidden": 10**9}, lambda c: {**c, "layers": 0},
            lambda c: {**c, "arch": "x" * 100}, lambda c: {**c, "step": float("nan")}, lambda c: {**c, "hidden": "64"},
            lambda c: {**c, "obstacle_mean": [1.0]}, lambda c: {**c, "human_nodes": -1}, lambda c: {**c, "robot": "panda"},
            lambda c: {k: v for k, v in c.items() if k != "hidden"}, lambda c: {**c, "extra": 1},
        ])
        data["config"] = change(data["config"])
    elif kind == "weights":
        name = r.choice(list(data["state_dict"]))
        tensor = data["state_dict"][name]
        data["state_dict"][name] = r.choice([
            lambda t: torch.full_like(t, float("nan")), lambda t: torch.full_like(t, float("inf")), lambda t: t.reshape(-1)[:1],
            lambda t: t.to(torch.float16), lambda t: t.to(torch.int64), lambda t: torch.cat([t, t]), lambda t: t * 1e30,
        ])(tensor)
    elif kind == "tags":
        key = r.choice(["format", "robot", "state_dict", "config"])
        data[key] = r.choice(["kgp-model/9", 7, None, [], "panda"])
    else:
        target.write_bytes(pickle.dumps({"format": "kgp-model/1", "robot": "ur5e"}, protocol=r.choice([2, 4, 5])))
        return
    torch.save(data, target)


# -- outcomes -------------------------------------------------------------------------------------
def digest(paths) -> dict[str, str]:
    return {str(p): hashlib.sha256(Path(p).read_bytes()).hexdigest() for p in paths if Path(p).is_file()}


def one_error_line(result: dict, allow_before: tuple[str, ...] = ()) -> bool:
    lines = [line for line in result["err"].strip().splitlines() if not line.startswith(allow_before or ("\0",))]
    return len(lines) == 1 and lines[0].startswith("kgp: error: ") and len(lines[0]) <= 400


def run_driver(cases: list[dict], folder: Path) -> dict[str, dict]:
    cases_file, results_file = folder / "cases.json", folder / "results.jsonl"
    cases_file.write_text(json.dumps(cases))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(DRIVER.parents[1]), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, str(DRIVER), str(cases_file), str(results_file)], capture_output=True, text=True,
                          timeout=60 + TIME_BOUND_S * len(cases), env=env)
    rows = [json.loads(line) for line in results_file.read_text().splitlines()] if results_file.exists() else []
    done = {row["id"]: row for row in rows if "code" in row}
    started = [row["id"] for row in rows if row.get("start")]
    assert proc.returncode == 0 and len(done) == len(cases), (
        f"the driver ended with {proc.returncode} during case {started[-1] if started else None}: {proc.stderr[-2000:]}")
    return done


def check(result: dict, case: dict, time_bound_s: float = TIME_BOUND_S) -> None:
    """The rule every case must follow, within ``time_bound_s``; ``case["accept"]`` checks a run that exited 0."""
    where = f"{case['id']} {case.get('what', '')}: code {result['code']}, {result['seconds']:.1f} s, stderr {result['err'][-600:]!r}"
    assert result["seconds"] < time_bound_s, where
    assert "Traceback" not in result["err"] and "internal error" not in result["err"], where
    code = result["code"]
    if code == 0:
        case["accept"](result)
    elif code == 1 and case.get("may_fail"):  # plan: no path found, said in the table, no error line
        assert "status" in result["out"] and "kgp: error" not in result["err"], where
    else:
        assert code == 2 and one_error_line(result, case.get("allow_before", ())), where


# -- fixtures --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def oracle_file(tmp_path_factory) -> Path:
    return make_dataset(tmp_path_factory.mktemp("fuzz-data"), per=4, names=("ws01", "small"), test_every=2)


@pytest.fixture(scope="module")
def tiny_model(tmp_path_factory) -> Path:
    from kgp.model import KGNet, ModelConfig, save_checkpoint

    path = tmp_path_factory.mktemp("fuzz-model") / "tiny.pt"
    save_checkpoint(path, KGNet(ModelConfig(hidden=8, layers=1, robot="ur5e")))
    return path


def accept_workspace(path: Path):
    def accept(result: dict) -> None:
        workspace = load_workspace(path)  # what the command accepted loads here too, within every limit
        for box in workspace.obstacles:
            assert all(SIZE_RANGE_M[0] <= s <= SIZE_RANGE_M[1] for s in box.size)
            assert all(abs(c) <= MAX_COORDINATE_M for c in box.center) and all(abs(a) <= MAX_ANGLE_RAD for a in box.rpy)
        assert workspace.name in result["out"]

    return accept


def accept_path(workspace_path: Path, path_json: Path):
    """A reported path must avoid every obstacle the user wrote: densified, each configuration is valid."""

    def accept(result: dict) -> None:
        from kgp.collision import CollisionChecker
        from kgp.robot import UR5E
        from kgp.robot.metrics import densify

        data = json.loads(path_json.read_text())
        waypoints = np.asarray(data["waypoints"], dtype=float)
        workspace = load_workspace(workspace_path)
        dense = densify(waypoints, 0.01)
        with CollisionChecker(workspace) as checker:
            assert all(checker.is_valid(q) for q in dense)
        points = UR5E.joint_positions(dense, np.asarray(workspace.base))
        for box in workspace.obstacles:  # and, independently of pybullet, no joint centre inside a box
            inside = box.contains(points.reshape(-1, 3)).reshape(points.shape[:2])
            assert not np.any(inside), (box, np.argwhere(inside)[:5].tolist(), points[np.nonzero(inside)][:3].tolist())

    return accept


# -- the suite ---------------------------------------------------------------------------------------
def test_fuzz_every_reading_command(tmp_path, oracle_file, tiny_model):
    r = random.Random(SEED)
    cases: list[dict] = []
    inputs: list[Path] = []

    for n in range(EXAMPLES):  # workspaces: check all, plan through some
        source = r.choice(WORKSPACE_FILES)
        path = tmp_path / f"ws{n}{source.suffix}"
        text = mutate_yaml(source.read_text(), r)
        path.write_text(text, encoding="utf-8")
        motion = source.with_name(source.stem + ".csv")
        if motion.exists():
            shutil.copy(motion, tmp_path / motion.name)
        inputs.append(path)
        cases.append({"id": f"workspace-{n}", "what": source.name, "argv": ["workspace", "check", str(path), "--samples", "10", "--pairs", "0"],
                      "accept": accept_workspace(path)})
        if n % 8 == 0:  # a plan in a workspace changed within the limits: a reported path must avoid every box
            mild = tmp_path / f"mild{n}{source.suffix}"
            found = list(NUMBER.finditer(source.read_text()))
            m = r.choice(found)
            mild.write_text(source.read_text()[: m.start()] + r.choice(MILD_NUMBERS) + source.read_text()[m.end():])
            inputs.append(mild)
            out = tmp_path / f"path{n}.json"
            planner = r.choice(["rrtconnect", "kg-b", "kg-hybrid"])
            cases.append({"id": f"plan-{n}", "what": f"{source.name} {planner}", "may_fail": True, "accept": accept_path(mild, out),
                          "argv": ["plan", "-w", str(mild), "--planner", planner, "--time", "0.5", "--out", str(out),
                                   "--seed", str(n)]})

    for n in range(max(EXAMPLES // 2, 4)):  # datasets: info all, train and bench some
        path = tmp_path / f"data{n}.h5"
        mutate_dataset(oracle_file, path, r)
        inputs.append(path)
        cases.append({"id": f"info-{n}", "argv": ["oracle", "info", str(path)], "accept": lambda result: None})
        if n % 5 == 0:
            run = tmp_path / f"run{n}"

            def trained(result, run=run):
                log = (run / "train_log.csv").read_text()
                assert (run / "last.pt").is_file() and "nan" not in log.lower() and "inf" not in log.lower()

            cases.append({"id": f"train-{n}", "accept": trained, "allow_before": ("epoch ",),
                          "argv": ["train", "--data", str(path), "--out", str(run), "--epochs", "1", "--hidden", "8", "--layers", "1"]})
        if n % 10 == 0:
            bench = tmp_path / f"bench{n}"
            cases.append({"id": f"bench-{n}", "accept": lambda result, bench=bench: (bench / "runs.csv").stat().st_size > 0,
                          "argv": ["bench", "--data", str(path), "--model", str(tiny_model), "--planners", "kg-b", "--against",
                                   "rrt", "--limit", "1", "--max-time", "0.2", "--jobs", "1", "--out", str(bench)]})

    models = sorted((SHIPPED.parent / "models").glob("*.pt"))
    for n in range(max(EXAMPLES // 3, 4)):  # checkpoints
        path = tmp_path / f"model{n}.pt"
        mutate_checkpoint(r.choice(models), path, r)
        inputs.append(path)
        out = tmp_path / f"kgpath{n}.json"
        cases.append({"id": f"model-{n}", "may_fail": True, "accept": accept_path(SHIPPED / "train" / "ws01.yaml", out),
                      "argv": ["plan", "-w", str(SHIPPED / "train" / "ws01.yaml"), "--planner", "kg-b", "--model", str(path),
                               "--start", START, "--goal", GOAL, "--time", "0.3", "--out", str(out)]})

    before = digest(inputs)
    results = run_driver([{k: v for k, v in c.items() if k in ("id", "argv")} for c in cases], tmp_path)
    assert digest(inputs) == before, "a command changed its input file"
    for case in cases:
        check(results[case["id"]], case)
    assert max(row["peak_mib"] for row in results.values()) < MEMORY_BOUND_MIB
    outcomes = [results[c["id"]]["code"] for c in cases]
    kinds = sorted({c["id"].split("-")[0] for c in cases})
    print("fuzz:", "; ".join(f"{k}: " + ", ".join(f"exit {code} x{sum(1 for c in cases if c['id'].split('-')[0] == k and results[c['id']]['code'] == code)}"
                                                   for code in (0, 1, 2)) for k in kinds),
          f"; slowest {max(r['seconds'] for r in results.values()):.1f} s; peak {max(r['peak_mib'] for r in results.values()):.0f} MiB")
    assert outcomes.count(2) >= len(cases) // 4 and outcomes.count(0) >= 3  # the mutations reach both outcomes


@pytest.mark.parametrize("what", ["alias bomb", "damaged dataset", "truncated checkpoint"])
def test_fuzz_cases_as_the_user_sees_them(tmp_path, oracle_file, what):
    """Real processes: the exit code and the whole of stderr, nothing more."""
    if what == "alias bomb":
        path = tmp_path / "bomb.yaml"
        path.write_text((SHIPPED / "train" / "ws01.yaml").read_text().replace("name: ws01", "name:" + BOMB, 1))
        argv = ["workspace", "check", str(path)]
    elif what == "damaged dataset":
        path = tmp_path / "bad.h5"
        shutil.copy(oracle_file, path)
        with h5py.File(path, "r+") as f:
            offsets = f["paths/offsets"][()]
            del f["paths/offsets"]
            f.create_dataset("paths/offsets", data=offsets[::-1].copy())
        argv = ["oracle", "info", str(path)]
    else:
        path = tmp_path / "cut.pt"
        data = (SHIPPED.parent / "models" / "kg-static.pt").read_bytes()
        path.write_bytes(data[: len(data) // 2])
        argv = ["plan", "-w", str(SHIPPED / "train" / "ws01.yaml"), "--model", str(path)]
    before = digest([path])
    proc = subprocess.run([sys.executable, "-m", "kgp", *argv], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("kgp: error: "), proc.stderr
    assert digest([path]) == before


# -- the loader on its own, as a property --------------------------------------------------------------
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(min_value=-(10**30), max_value=10**30),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=80))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=5), st.dictionaries(st.text(max_size=10), inner, max_size=5)),
                      max_leaves=30)
KEYS = st.sampled_from(["format", "name", "robot", "base", "obstacles", "human", "center", "size", "rpy"])


@settings(max_examples=max(EXAMPLES * 2, 60), deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(st.dictionaries(KEYS, VALUES, max_size=6), st.lists(st.dictionaries(KEYS, VALUES, max_size=5), max_size=4), st.booleans())
def test_the_loader_accepts_a_valid_workspace_or_refuses_with_a_workspace_error(top, boxes, valid_base):
    """Any YAML mapping: a Workspace within every limit, or WorkspaceError, never another exception."""
    data = {"format": "kgp-workspace/1", "name": "fuzz", **top}
    if valid_base:
        data["obstacles"] = [{"name": f"b{i}", "center": [0.5, 0.2 * i, 0.3], "size": [0.1, 0.1, 0.1], **box} for i, box in enumerate(boxes)]
    text = yaml.safe_dump(data, allow_unicode=True)
    try:
        workspace = Workspace.from_yaml(text, source="fuzz.yaml")
    except WorkspaceError as exc:
        assert str(exc).startswith("fuzz.yaml: ") and len(str(exc)) < 1000
        return
    for box in workspace.obstacles:
        assert all(SIZE_RANGE_M[0] <= s <= SIZE_RANGE_M[1] for s in box.size)
        assert all(abs(c) <= MAX_COORDINATE_M for c in box.center)
    assert Workspace.from_yaml(workspace.to_yaml(), source="again") == workspace  # what is accepted round-trips
