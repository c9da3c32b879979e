"""A round's output file: the oracle format plus ``/problems/round`` and the ``rounds`` attribute
(docs/formats.md, "A DAgger round's output"; key names in :mod:`kgp.files.formats`)."""

from __future__ import annotations

import json
import os

import numpy as np

from kgp.errors import FormatError
from kgp.files.atomic import atomic_path
from kgp.files.formats import ORACLE_PROBLEMS, ORACLE_ROUND, ORACLE_ROUNDS
from kgp.oracle.dataset import OracleDataset, read_dataset, write_dataset
from kgp.oracle.dataset.reader import round_entries


def read_rounds(path: str | os.PathLike, dataset: OracleDataset | None = None) -> tuple[list[dict], np.ndarray]:
    """The ``rounds`` attribute (a list of dicts; [] for an oracle file) and ``/problems/round`` (P,) int64.

    A file without them is an oracle file: every problem is round 0.
    """
    import h5py

    dataset = dataset if dataset is not None else read_dataset(path)
    rounds = round_entries(dataset, str(path))
    with h5py.File(path, "r") as f:
        node = f[ORACLE_PROBLEMS].get(ORACLE_ROUND)
        if node is None:
            number = np.zeros(len(dataset), dtype=np.int64)
        else:
            if getattr(node, "dtype", None) is None or node.dtype.kind not in "iu" or node.shape != (len(dataset),):
                raise FormatError(f"{path}: /{ORACLE_PROBLEMS}/{ORACLE_ROUND} must hold {len(dataset)} integers; the file is damaged")
            number = node[()].astype(np.int64)
    known = {r["round"] for r in rounds}
    if np.any(number < 0) or not set(np.unique(number).tolist()) <= known | {0}:
        raise FormatError(f"{path}: /{ORACLE_PROBLEMS}/{ORACLE_ROUND} names rounds the {ORACLE_ROUNDS!r} attribute does not describe")
    return rounds, number


def write_augmented(path: str | os.PathLike, dataset: OracleDataset, number: np.ndarray, rounds: list[dict]) -> None:
    """``dataset`` via :func:`write_dataset`, plus ``/problems/round`` and the ``rounds`` attribute, atomically."""
    import h5py

    with atomic_path(path) as tmp:
        write_dataset(tmp, dataset)
        with h5py.File(tmp, "r+") as f:
            f[ORACLE_PROBLEMS].create_dataset(ORACLE_ROUND, data=np.asarray(number, dtype=np.int64))
            f.attrs[ORACLE_ROUNDS] = json.dumps(rounds, allow_nan=False)
