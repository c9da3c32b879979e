"""Writing an oracle dataset: the whole file at once, atomically (a reader sees the old file or the new)."""

from __future__ import annotations

import os
from datetime import datetime, timezone

import numpy as np

from kgp import __version__
from kgp.files.atomic import atomic_path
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
    ORACLE_WORKSPACE_INDEX,
    ORACLE_WORKSPACE_YAML,
    ORACLE_WORKSPACES,
)
from kgp.oracle.dataset.records import DTYPES, OracleDataset


def write_dataset(path: str | os.PathLike, dataset: OracleDataset) -> None:
    """Write ``dataset`` to ``path`` as a whole, atomically (old file or new, never half)."""
    import h5py

    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            root = {"kgp_version": __version__, "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds")}
            root.update({k: v for k, v in dataset.attrs.items() if k in ("created_utc",)})
            root.update(dataset.settings.to_attrs())
            root["format"] = ORACLE_FORMAT
            for key, value in root.items():
                f.attrs[key] = value
            group = f.create_group(ORACLE_WORKSPACES)
            for i, (name, workspace) in enumerate(dataset.workspaces.items()):
                sub = group.create_group(name)
                sub.attrs[ORACLE_WORKSPACE_YAML] = workspace.to_yaml()
                sub.attrs[ORACLE_WORKSPACE_INDEX] = i
            problems = f.create_group(ORACLE_PROBLEMS)
            for key, (kind, _) in ORACLE_PROBLEM_ARRAYS.items():
                _store(problems, key, getattr(dataset, key), kind)
            for key, (kind, _) in ORACLE_HUMAN_ARRAYS.items():  # a static run's file has neither
                if getattr(dataset, key) is not None:
                    _store(problems, key, getattr(dataset, key), kind)
            if dataset.motion is not None:
                group = f.create_group(ORACLE_MOTION)
                group.attrs[ORACLE_MOTION_SOURCE] = dataset.motion.source
                group.attrs[ORACLE_MOTION_SHA256] = dataset.motion.sha256
                group.create_dataset(ORACLE_MOTION_TIMES, data=dataset.motion.motion.times)
                group.create_dataset(ORACLE_MOTION_JOINTS, data=dataset.motion.motion.joints)
            paths = f.create_group(ORACLE_PATHS)
            offsets, waypoints = ORACLE_PATH_KEYS
            paths.create_dataset(offsets, data=dataset.offsets.astype(np.int64))
            paths.create_dataset(waypoints, data=np.asarray(dataset.waypoints, dtype=np.float64).reshape(-1, 6))


def _store(group, key: str, values, kind: str) -> None:
    """``values`` as the dataset ``key`` of ``group``: UTF-8 strings, int64 or float64 (``kind``)."""
    import h5py

    if kind == "text":
        group.create_dataset(key, data=np.asarray(values, dtype=object), dtype=h5py.string_dtype())
    else:
        group.create_dataset(key, data=np.asarray(values, dtype=DTYPES[kind]))
