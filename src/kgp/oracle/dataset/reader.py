"""Reading an oracle dataset: one clear :class:`~kgp.errors.FormatError` line for anything that is not one.

A file is read once in a child process first (:func:`kgp.oracle.dataset.probe.probe`), then
here; what it holds must then pass :func:`kgp.oracle.dataset.invariants.check_dataset`.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from kgp.errors import FormatError, shown
from kgp.files.formats import (
    ORACLE_FORMAT,
    ORACLE_HUMAN_ARRAYS,
    ORACLE_MOTION,
    ORACLE_MOTION_JOINTS,
    ORACLE_MOTION_SHA256,
    ORACLE_MOTION_SOURCE,
    ORACLE_MOTION_TIMES,
    ORACLE_PATH_KEYS,
    ORACLE_PATHS,
    ORACLE_PROBLEM_ARRAYS,
    ORACLE_PROBLEMS,
    ORACLE_ROUNDS,
    ORACLE_WORKSPACE_INDEX,
    ORACLE_WORKSPACE_YAML,
    ORACLE_WORKSPACES,
)
from kgp.files.reading import require_regular
from kgp.human import HumanMotion
from kgp.oracle.dataset.invariants import check_dataset
from kgp.oracle.dataset.probe import probe
from kgp.oracle.dataset.records import OracleDataset
from kgp.oracle.dataset.settings import OracleSettings, plain
from kgp.oracle.human import OracleMotion
from kgp.world.workspace import Workspace


def read_dataset(path: str | os.PathLike) -> OracleDataset:
    """Read an oracle file; FormatError with one clear line for anything that is not one."""
    path = Path(path)
    if not path.exists():
        raise FormatError(f"{path}: no such file")
    require_regular(path, "dataset", FormatError)  # a FIFO would hang the HDF5 library, a device feed it forever
    probe(path, _read_dataset)
    return _read_dataset(path)


def _read_dataset(path: Path) -> OracleDataset:
    import h5py

    try:
        handle = h5py.File(path, "r")
    except OSError:
        raise FormatError(f"{path}: not an HDF5 file, or a truncated one; expected a {ORACLE_FORMAT} dataset") from None
    try:
        with handle as f:
            tag = f.attrs.get("format")
            tag = tag.decode() if isinstance(tag, bytes) else tag
            if tag != ORACLE_FORMAT:
                raise FormatError(f"{path}: format is {shown(tag)}, expected {ORACLE_FORMAT!r} (a `kgp oracle` dataset)")
            _check_sizes(f, path)
            try:
                dataset = _contents(f, path)
            except KeyError as exc:
                raise FormatError(f"{path}: missing {exc.args[0] if exc.args else 'a dataset'}; the file is not a complete {ORACLE_FORMAT} dataset") from None
            except (TypeError, ValueError, AttributeError, OverflowError, OSError) as exc:
                # h5py's answers to a node of the wrong kind (a group for a dataset), an unreadable chunk, a value of the wrong type
                raise FormatError(f"{path}: not a readable {ORACLE_FORMAT} dataset ({exc.__class__.__name__}); the file is damaged") from None
    except (OSError, RuntimeError, ValueError, TypeError, KeyError) as exc:
        # h5py reading a damaged structure (attributes, headers) outside the datasets' own checks
        raise FormatError(f"{path}: not a readable {ORACLE_FORMAT} dataset ({exc.__class__.__name__}); the file is damaged") from None
    check_dataset(dataset, str(path))
    return dataset


def _contents(f, path: Path) -> OracleDataset:
    """Everything an open file holds, as read (KeyError for a missing node)."""
    attrs = {k: plain(v, "") for k, v in f.attrs.items()}
    settings = OracleSettings.from_attrs(attrs, str(path))
    workspaces = _workspaces(f[ORACLE_WORKSPACES], path)
    problems, paths = f[ORACLE_PROBLEMS], f[ORACLE_PATHS]
    columns = {key: _array(problems, key, kind, path) for key, (kind, _) in ORACLE_PROBLEM_ARRAYS.items()}
    offsets, waypoints = ORACLE_PATH_KEYS
    return OracleDataset(
        settings=settings,
        workspaces=workspaces,
        **columns,
        offsets=_array(paths, offsets, "int", path),
        waypoints=_array(paths, waypoints, "float", path),
        **{key: _array(problems, key, kind, path) if key in problems else None for key, (kind, _) in ORACLE_HUMAN_ARRAYS.items()},
        motion=_read_motion(f[ORACLE_MOTION], path) if ORACLE_MOTION in f else None,
        attrs=attrs,
    )


def _workspaces(group, path: Path) -> dict[str, Workspace]:
    """``/workspaces``: name -> workspace, in run order (each subgroup's ``index`` attribute)."""
    named = []
    for name in group:
        sub = group[name]
        ws = Workspace.from_yaml(sub.attrs[ORACLE_WORKSPACE_YAML], source=f"{path}:/{ORACLE_WORKSPACES}/{name}")
        if ws.name != name:
            raise FormatError(f"{path}: /{ORACLE_WORKSPACES}/{shown(name)} holds a workspace named {ws.name!r}; the file is damaged")
        named.append((int(sub.attrs.get(ORACLE_WORKSPACE_INDEX, len(named))), name, ws))
    return {name: ws for _, name, ws in sorted(named)}


def _array(group, key: str, kind: str, path: Path) -> np.ndarray:
    """The dataset ``key`` of ``group`` as stored ``kind`` says: str for ``text``, int64 for ``int``, float64 for
    ``float`` (integers accepted); FormatError for a dataset of another kind."""
    node = group[key]
    if kind == "text":
        if node.dtype.kind not in "OSU":
            raise FormatError(f"{path}: /{ORACLE_PROBLEMS}/{key} holds {node.dtype} values, expected text")
        return np.array(node.asstr()[()], dtype=str)
    dtype = getattr(node, "dtype", None)
    if dtype is None or dtype.kind not in ("iu" if kind == "int" else "fiu"):
        raise FormatError(f"{path}: {node.name} holds {dtype} values, expected {'integers' if kind == 'int' else 'numbers'}; the file is damaged")
    return node[()].astype(np.int64 if kind == "int" else np.float64)


def _check_sizes(f, path: Path) -> None:
    """Refuse a file whose datasets claim more bytes than it holds (a damaged shape would make the reader allocate them)."""
    import h5py

    budget = path.stat().st_size + (1 << 20)
    found: list[str] = []

    def visit(name, node) -> None:
        if isinstance(node, h5py.Dataset) and not found:
            try:
                size = int(np.prod(node.shape, dtype=object)) * node.dtype.itemsize if node.shape is not None else 0
            except (TypeError, ValueError):
                size = budget + 1
            if size > budget:
                found.append(name)

    try:
        f.visititems(visit)
    except (RuntimeError, OSError, KeyError, ValueError, TypeError):
        raise FormatError(f"{path}: the HDF5 structure is damaged; expected a {ORACLE_FORMAT} dataset") from None
    if found:
        raise FormatError(f"{path}: /{found[0]} claims more data than the file holds; the file is damaged")


def _read_motion(group, path: Path) -> OracleMotion:
    """The ``/human`` group: the motion, its source and its digest (checked against the arrays)."""
    motion = HumanMotion(times=group[ORACLE_MOTION_TIMES][()], joints=group[ORACLE_MOTION_JOINTS][()])
    source = plain(group.attrs.get(ORACLE_MOTION_SOURCE, ""), "str")
    stored = plain(group.attrs.get(ORACLE_MOTION_SHA256, ""), "str")
    out = OracleMotion(motion, source)
    if stored and stored != out.sha256:
        raise FormatError(f"{path}: /{ORACLE_MOTION} does not match its own sha256 attribute; the file is damaged")
    return out


def round_entries(dataset: OracleDataset, source: str) -> list[dict]:
    """The ``rounds`` attribute of a DAgger round's output (docs/formats.md), oldest round first; [] for an
    oracle file. Each entry is a dict with an int ``round`` and ``complete`` (False while the round is unfinished).

    Raises:
        FormatError: the attribute is not such a list (the file is damaged); ``source`` names the file.
    """
    text = dataset.attrs.get(ORACLE_ROUNDS)
    if text is None:
        return []
    try:
        rounds = json.loads(text)
    except (TypeError, ValueError, RecursionError):
        raise FormatError(f"{source}: the {ORACLE_ROUNDS!r} attribute is not JSON; the file is damaged") from None
    if not isinstance(rounds, list) or not all(isinstance(r, dict) and isinstance(r.get("round"), int) for r in rounds):
        raise FormatError(f"{source}: the {ORACLE_ROUNDS!r} attribute must be a list of rounds; the file is damaged")
    return rounds


def refuse_unfinished_round(dataset: OracleDataset, source: str) -> None:
    """Refuse (FormatError, one line) a DAgger round's output whose last round is unfinished (a killed
    ``kgp aggregate``: its labels wait in the journal, the file holds only part of them)."""
    unfinished = [r["round"] for r in round_entries(dataset, source) if not r.get("complete")]
    if unfinished:
        raise FormatError(f"{source}: DAgger round {unfinished[-1]} is unfinished (kgp aggregate was stopped); "
                          "rerun the same kgp aggregate command to finish it, then use its output")
