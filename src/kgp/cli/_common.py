"""Option aliases and helpers shared by the command groups."""

from __future__ import annotations

import math
import os
import typing
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.console import Console

from kgp.backends import backend_help
from kgp.errors import ConfigurationError, FileExistsKgpError, OutputError
from kgp.files.atomic import check_destination

#: Tables and progress go to stderr? No: results go to stdout, diagnostics to stderr.
console = Console()
err_console = Console(stderr=True)

Force = Annotated[bool, typer.Option("--force", help="Overwrite existing output files.")]
#: Largest --seed: OMPL and numpy take 32-bit seeds here and there; every seed kgp derives fits in int64.
MAX_SEED = 2**32 - 1
#: Largest magnitude of any integer option (int64: HDF5, numpy and torch store them).
MAX_INT = 2**63 - 1
Seed = Annotated[int, typer.Option("--seed", min=0, max=MAX_SEED, help=f"Seed of every random choice (0 to {MAX_SEED}).")]
Jobs = Annotated[int, typer.Option("--jobs", "-j", help="Worker processes (default: all cores).", min=0)]


def _backend(name: str) -> str:
    from kgp.backends import check_backend

    return check_backend(name)


Backend = Annotated[str, typer.Option("--backend", "--checker", callback=_backend, help=f"Collision checker backend: {backend_help()} (--checker: its old name, kept).")]


def _motion_check(name: str) -> str:
    from kgp.collision import MOTION_CHECKS

    if name not in MOTION_CHECKS:
        from kgp.errors import InputError

        raise InputError(f"unknown motion check {name!r}; allowed: {', '.join(MOTION_CHECKS)}")
    return name


MotionCheck = Annotated[str, typer.Option("--motion-check", callback=_motion_check, help="sampled (states every --resolution) or certified (proved free by conservative advancement; fast checker only).")]


def _queries(mode: str) -> str:
    from kgp.sampling.task_queries import check_queries

    return check_queries(mode)


Queries = Annotated[str, typer.Option("--queries", callback=_queries, help="uniform (both ends uniform in the joint limits), task (stow start -> a pose in the scene's task region, by IK) or mixed (every second problem task-like).")]


def _kinds(annotation) -> set:
    """The scalar types an option annotation holds: ``Optional[List[float]]`` -> {float, NoneType}."""
    args = typing.get_args(annotation)
    if not args:
        return {annotation}
    return set().union(*(_kinds(a) for a in args))


def _guarded(previous):
    def check(ctx, param, value):
        values = value if isinstance(value, (list, tuple)) else [value]
        for v in values:
            if isinstance(v, float) and not math.isfinite(v):
                raise typer.BadParameter(f"must be a finite number, got {v}", ctx=ctx, param=param)
            if isinstance(v, int) and not isinstance(v, bool) and abs(v) > MAX_INT:
                raise typer.BadParameter(f"must be an integer of magnitude at most 2**63 - 1, got one of {len(str(v))} digits", ctx=ctx, param=param)
        return previous(ctx, param, value) if previous is not None else value

    return check


def guard_numbers(command):
    """Refuse NaN and infinity for every float option and int64 overflow for every int option of ``command``.

    Click's ``min=``/``max=`` let ``inf`` through (and NaN compares false with
    every bound); a number nobody meant then reaches arithmetic deep inside a run.
    Applied once to the whole command tree, so a new option is guarded too.
    """
    for param in getattr(command, "params", []):
        descriptor = getattr(param, "type_descriptor", None)
        kinds = _kinds(getattr(descriptor, "annotation", None))
        if kinds & {float, int}:
            param.callback = _guarded(param.callback)
    for sub in getattr(command, "commands", {}).values():
        guard_numbers(sub)
    return command


def refuse_overwrite(path: Path, force: bool, what: str = "") -> None:
    """Refuse an output ``path`` that is not a regular file or a new path (whatever ``force`` says: a device,
    a FIFO, a folder), an existing one without ``--force``, or one whose folder cannot be written."""
    check_destination(path, what)
    if path.exists() and not force:
        raise FileExistsKgpError(path)
    folder = Path(os.path.abspath(path)).parent
    while not folder.exists() and folder != folder.parent:  # atomic writes create missing folders
        folder = folder.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {(what + ' ') if what else ''}{path}: {folder} is not a writable folder")


def check_outputs(outputs: dict[str, Path | None], force: bool) -> None:
    """Every output of one command, before any work: each as :func:`refuse_overwrite` wants it, and no two
    the same file once resolved (``out/sub/../a.yaml`` is ``out/a.yaml``; a link or hard link is its target).

    Args:
        outputs: option name ("--out") -> the path given, or None when not given.
    """
    given = [(option, Path(path)) for option, path in outputs.items() if path is not None]
    for option, path in given:
        refuse_overwrite(path, force, option)
    for i, (first, a) in enumerate(given):
        for second, b in given[i + 1:]:
            same = a.resolve() == b.resolve()
            if not same and a.exists() and b.exists():
                same = os.path.samefile(a, b)
            if same:
                raise OutputError(f"{first} and {second} are the same file ({a}); give each output its own path")


def parse_configuration(text: str, degrees: bool = False, what: str = "configuration") -> np.ndarray:
    """``"q1,...,q6"`` -> array (6,) [rad]."""
    parts = [p for p in text.replace(" ", ",").split(",") if p]
    try:
        values = np.array([float(p) for p in parts])
    except ValueError:
        raise ConfigurationError(f"{what} must be 6 comma-separated numbers, got {text!r}") from None
    if values.shape != (6,):
        raise ConfigurationError(f"{what} must have 6 joint values, got {len(values)}")
    return np.radians(values) if degrees else values


ModelPath = Annotated[Path | None, typer.Option("--model", help="Model checkpoint, or a shipped model: kg-general (the default: the scene families and the disassembly cell), kg-static (the paper's disassembly cell) or kg-dynamic (trained with the worker's arm).")]


def query_configuration(text: str, what: str, degrees: bool, checker) -> np.ndarray | None:
    """``--start``/``--goal``: None for ``random``, else a valid, collision-free (6,) [rad]."""
    if text == "random":
        return None
    q = checker.robot.validate(parse_configuration(text, degrees, what), what)
    if not checker.is_valid(q):
        touching = ", ".join(sorted({f"{a}-{b}" for a, b, _ in checker.contacts(q)})) or "?"
        raise ConfigurationError(f"{what} is in collision ({touching})")
    return q


def query(start: str, goal: str, degrees: bool, checker, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``--start``/``--goal`` as configurations [rad]; ``random`` ones drawn from ``seed``
    (reachable and non-trivial, keeping the other end if it was given)."""
    from kgp.planner.queries import random_query

    q_start = query_configuration(start, "--start", degrees, checker)
    q_goal = query_configuration(goal, "--goal", degrees, checker)
    if q_start is None or q_goal is None:
        return random_query(checker, np.random.default_rng(seed), start=q_start, goal=q_goal)
    return q_start, q_goal


PlannerOption = Annotated[list[str] | None, typer.Option("--option", help="KEY=VALUE: one of the planner's options (repeatable; docs/bench.md, 'Planners'), e.g. retreat=0 (kg-b without its searches from moved ends) or max_steps=100.")]
Port = Annotated[int, typer.Option("--port", min=1, max=65535, help="The viewer's port on 127.0.0.1 (refused if taken).")]


def serve_viewer(workspace, motion, port: int, seconds: float | None = None) -> None:
    """Serve ``kgp view``'s page (:mod:`kgp.viewer.server`) until Ctrl-C or ``seconds``, printing its URL."""
    from kgp.viewer.server import serve

    def announce(url: str) -> None:
        console.print(f"kgp view: {url} (Ctrl-C to stop)")

    serve(workspace, motion, port, seconds, announce)
