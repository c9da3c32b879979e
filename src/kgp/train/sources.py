"""The training data: one oracle dataset, or several read as one (``kgp train --data A --data B``).

Several files are concatenated in the order given: their workspaces (a name in two files must
be the same layout there), their problems and paths. Only static datasets of one robot combine
(a file with the worker's arm trains alone); each file keeps its own splits (a later file's problems of
a scene an earlier one also holds are numbered after the earlier's), and the first
file's settings stand for the whole (training reads only the robot from them).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from kgp.errors import InputError
from kgp.model import sha256_file
from kgp.oracle.dataset import OracleDataset, OracleRecord, build_dataset, read_dataset
from kgp.oracle.dataset.reader import refuse_unfinished_round

DataPaths = str | os.PathLike | Sequence[str | os.PathLike]


def data_paths(data: DataPaths) -> list[Path]:
    """``data`` as a list of paths (one path, or several)."""
    paths = [Path(data)] if isinstance(data, (str, os.PathLike)) else [Path(p) for p in data]
    if not paths:
        raise InputError("--data needs at least one oracle dataset")
    if len({p.resolve() for p in paths}) != len(paths):
        raise InputError("--data names the same file twice")
    return paths


def read_training_data(data: DataPaths) -> tuple[OracleDataset, dict[str, str]]:
    """The dataset to train on and its provenance ``{"path", "sha256"}``.

    For one file: that file and its SHA-256 (what a checkpoint has always recorded). For several: the
    paths joined by ``", "`` and the SHA-256 of their SHA-256s in order, so that a resumed run refuses
    another list of files, or the same files in another order.
    """
    paths = data_paths(data)
    datasets = []
    for path in paths:
        dataset = read_dataset(path)
        refuse_unfinished_round(dataset, str(path))  # a killed aggregate's output holds only part of its labels
        datasets.append(dataset)
    digests = [sha256_file(p) for p in paths]
    if len(paths) == 1:
        return datasets[0], {"path": str(paths[0]), "sha256": digests[0]}
    combined = hashlib.sha256("\n".join(digests).encode()).hexdigest()
    return _concatenate(datasets, paths), {"path": ", ".join(str(p) for p in paths), "sha256": combined}


def _renumbered(new: list[OracleRecord], earlier: list[OracleRecord], path: Path) -> list[OracleRecord]:
    """``new``'s records, those of a workspace an earlier file already numbered moved past its numbers.

    Two oracle runs in one scene (uniform queries, then task-like ones) both count from 0; their problems
    are different queries and train together. The same query (workspace, start and goal) in two files is
    refused: it is the same problem given twice (a DAgger round's output holds its input's problems)."""
    seen = {(r.workspace, r.start.tobytes(), r.goal.tobytes()) for r in earlier}
    same = next((r for r in new if (r.workspace, r.start.tobytes(), r.goal.tobytes()) in seen), None)
    if same is not None:
        raise InputError(f"{path}: problem {same.index} of {same.workspace!r} is also in an earlier --data file")
    top: dict[str, int] = {}
    for r in earlier:
        top[r.workspace] = max(top.get(r.workspace, -1), r.index)
    if not any(r.workspace in top for r in new):
        return new
    return [replace(r, index=r.index + top[r.workspace] + 1) if r.workspace in top else r for r in new]


def _concatenate(datasets: list[OracleDataset], paths: list[Path]) -> OracleDataset:
    first = datasets[0]
    workspaces = {}
    records = []
    for dataset, path in zip(datasets, paths):
        if dataset.settings.robot != first.settings.robot:
            raise InputError(f"{path} holds {dataset.settings.robot} problems, {paths[0]} {first.settings.robot}: "
                             "one training set holds one robot's")
        if dataset.human is not None or dataset.motion is not None:
            raise InputError(f"{path} has the worker's arm; only static datasets train together (give it alone)")
        for name, workspace in dataset.workspaces.items():
            if name in workspaces and workspaces[name].to_yaml() != workspace.to_yaml():
                raise InputError(f"workspace {name!r} differs between the --data files; names must mean one layout")
            workspaces[name] = workspace
        records.extend(_renumbered(dataset.records(), records, path))
    return build_dataset(first.settings, workspaces, records, attrs=dict(first.attrs))
