"""Problem files (``kgp-problem/1``): one planning query, a workspace file plus a start and a goal.

A problem file names its workspace by path (relative to the problem file's folder), so
that many problems can share one cell; ``kgp plan --problem`` plans it and ``kgp bench
--problems DIR`` benchmarks a folder of them. ``kgp workspace import --request`` writes
one from a MoveIt motion plan request. The layout is in docs/formats.md.

Loading validates what the file alone decides: the keys, the name, the workspace, and
the start and goal (6 finite joint angles [rad] within the robot's limits, in the robot's
joint order or by ``joint_names``). Whether start or goal is in collision depends on the
checker, so it is not a load error: :meth:`Problem.check_free` says it in one line.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from kgp.errors import ConfigurationError, InputError, ProblemError, shown
from kgp.files.atomic import atomic_write_text
from kgp.files.formats import PROBLEM_FORMAT, PROBLEM_KEYS, PROBLEM_REQUIRED
from kgp.files.numbers import as_number
from kgp.files.yaml_reader import NoAliasDumper, load_yaml, read_yaml_text
from kgp.world.workspace import Workspace, check_name, load_workspace


@dataclass(frozen=True, eq=False)
class Problem:
    """One query in one workspace.

    Attributes:
        name: the problem's name (the workspace name rule).
        workspace: the workspace it is posed in.
        start, goal: configurations [rad], (6,), in the robot's joint order, within its limits.
        workspace_path: the workspace file (absolute), written back relative to the problem file.
    """

    name: str
    workspace: Workspace
    start: np.ndarray
    goal: np.ndarray
    workspace_path: str = ""

    def __post_init__(self) -> None:
        try:
            check_name(self.name, "the problem name")
        except InputError as exc:
            raise ProblemError(str(exc)) from None
        robot = self.robot
        for label in ("start", "goal"):
            try:
                value = robot.validate(getattr(self, label), label)
            except ConfigurationError as exc:
                raise ProblemError(str(exc)) from None
            value.setflags(write=False)
            object.__setattr__(self, label, value)

    @property
    def robot(self):
        from kgp.robot import get_robot

        return get_robot(self.workspace.robot)

    def check_free(self, checker, source: str = "") -> None:
        """Raise ConfigurationError (one line, naming ``source`` and the contacts) if start or goal collides in ``checker``."""
        for label, q in (("start", self.start), ("goal", self.goal)):
            if not checker.is_valid(q):
                touching = ", ".join(sorted({f"{a}-{b}" for a, b, _ in checker.contacts(q)})) or "a joint limit"
                where = f"{source}: " if source else ""
                raise ConfigurationError(f"{where}the {label} of problem {self.name!r} is in collision in workspace "
                                         f"{self.workspace.name!r} ({touching})")

    def to_dict(self, relative_to: str | os.PathLike | None = None) -> dict[str, Any]:
        """The YAML mapping; the workspace path is written relative to the folder ``relative_to`` where given."""
        path = self.workspace_path
        if relative_to is not None and path and os.path.isabs(path):
            path = Path(os.path.relpath(path, relative_to)).as_posix()
        return {
            "format": PROBLEM_FORMAT,
            "name": self.name,
            "workspace": path,
            "joint_names": list(self.robot.joint_names),
            "start": [float(v) for v in self.start],
            "goal": [float(v) for v in self.goal],
        }

    def to_yaml(self, relative_to: str | os.PathLike | None = None) -> str:
        return yaml.dump(self.to_dict(relative_to), Dumper=NoAliasDumper, sort_keys=False, default_flow_style=None)


def _angles(raw: Any, label: str) -> list[float]:
    """``raw`` as a list of finite numbers, or ProblemError naming ``label``; its length is checked by the caller."""
    if not isinstance(raw, list):
        raise ProblemError(f"{label} must be a list of 6 joint angles [rad], got {shown(raw)}")
    out = []
    for value in raw:
        number = as_number(value)
        if number is None:
            raise ProblemError(f"{label} must be a list of 6 joint angles [rad], got {shown(raw)}")
        if not math.isfinite(number):
            raise ProblemError(f"{label} must hold finite joint angles [rad], got {shown(raw)}")
        out.append(number)
    return out


def _ordered(values: list[float], names: list[str] | None, robot, label: str) -> list[float]:
    """``values`` in the robot's joint order: as given, or read by ``names``."""
    if len(values) != 6 and names is None:
        raise ProblemError(f"{label} must have 6 joint angles (the robot's joints in order), got {len(values)}")
    if names is None:
        return values
    if len(values) != len(names):
        raise ProblemError(f"{label} has {len(values)} values for {len(names)} joint_names")
    by_name = dict(zip(names, values))
    return [by_name[name] for name in robot.joint_names]


def _joint_names(raw: Any, robot) -> list[str] | None:
    if raw is None:
        return None
    if not isinstance(raw, list) or not all(isinstance(n, str) for n in raw):
        raise ProblemError(f"joint_names must be a list of the robot's joint names, got {shown(raw)}")
    if len(set(raw)) != len(raw):
        raise ProblemError(f"joint_names names a joint twice: {shown(raw)}")
    missing = [n for n in robot.joint_names if n not in raw]
    unknown = [n for n in raw if n not in robot.joint_names]
    if missing or unknown:
        what = f"lacks {', '.join(missing)}" if missing else f"has {', '.join(unknown)}, not a joint of the robot"
        raise ProblemError(f"joint_names {what} (the robot's joints: {', '.join(robot.joint_names)})")
    return raw


def problem_from_dict(data: Any, base_dir: str | os.PathLike | None = None) -> Problem:
    """Build and validate a problem; ``base_dir`` (the problem file's folder) resolves the workspace path."""
    if not isinstance(data, dict):
        raise ProblemError(f"a problem file must be a YAML mapping with keys {', '.join(PROBLEM_KEYS)}")
    if data.get("format") != PROBLEM_FORMAT:
        raise ProblemError(f"format must be {PROBLEM_FORMAT!r}, got {shown(data.get('format'))}")
    # keys may be any YAML scalar: newlines and control characters are shown quoted, keeping one line
    unknown = sorted(k[:40] if isinstance(k, str) and k.isprintable() else shown(k, 40) for k in set(data) - set(PROBLEM_KEYS))
    if unknown:
        raise ProblemError(f"unknown key(s) {', '.join(unknown[:8])}; allowed: {', '.join(PROBLEM_KEYS)}")
    missing = [k for k in PROBLEM_REQUIRED if k not in data]
    if missing:
        raise ProblemError(f"missing key(s) {', '.join(missing)}")
    name = data["name"]
    if isinstance(name, (int, float)) and not isinstance(name, bool):
        name = str(name)  # `name: 7` means the name "7"
    try:
        check_name(name, "the problem name")
    except InputError as exc:
        raise ProblemError(str(exc)) from None
    where = data["workspace"]
    if not isinstance(where, str) or not where:
        raise ProblemError(f"workspace must be the path of a workspace YAML file (relative to this file), got {shown(where)}")
    path = Path(where) if base_dir is None or os.path.isabs(where) else Path(base_dir) / where
    try:
        workspace = load_workspace(path)
    except InputError as exc:
        raise ProblemError(f"workspace: {exc}") from None
    from kgp.robot import get_robot

    robot = get_robot(workspace.robot)
    names = _joint_names(data.get("joint_names"), robot)
    ends = {label: _ordered(_angles(data[label], label), names, robot, label) for label in ("start", "goal")}
    return Problem(name=name, workspace=workspace, start=np.array(ends["start"]), goal=np.array(ends["goal"]),
                   workspace_path=str(path.absolute()))


def load_problem(path: str | os.PathLike) -> Problem:
    """Read and validate a problem file; every error is one line starting with the file's path."""
    path = Path(path)
    data = load_yaml(read_yaml_text(path, "problem", ProblemError), str(path), ProblemError)
    try:
        return problem_from_dict(data, path.absolute().parent)
    except ProblemError as exc:
        raise ProblemError(f"{path}: {exc}") from None


def save_problem(problem: Problem, path: str | os.PathLike) -> None:
    """Write ``problem`` as YAML, atomically, its workspace referred to relative to ``path``."""
    atomic_write_text(path, problem.to_yaml(relative_to=Path(path).absolute().parent))


def problem_files(folder: str | os.PathLike) -> list[Path]:
    """The problem files among ``folder``'s ``*.yaml``, sorted by name.

    A workspace file there (``format: kgp-workspace/...``, as ``kgp workspace import`` may
    write beside its problems) is skipped; every other ``*.yaml`` counts as a problem file
    and is refused in one line by :func:`load_problem` if it is not one.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ProblemError(f"{folder}: not a folder of problem files")
    files = []
    for path in sorted(p for p in folder.glob("*.yaml") if p.is_file()):
        try:
            data = load_yaml(read_yaml_text(path, "problem", ProblemError), str(path), ProblemError)
        except (OSError, UnicodeDecodeError, ProblemError):
            data = None  # load_problem says what is wrong with it
        if isinstance(data, dict) and isinstance(data.get("format"), str) and data["format"].startswith("kgp-workspace/"):
            continue
        files.append(path)
    if not files:
        raise ProblemError(f"{folder}: no *.yaml problem files")
    return files
