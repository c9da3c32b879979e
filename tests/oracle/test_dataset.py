"""The HDF5 file and the journal: round trips, clear errors for anything else."""

from __future__ import annotations

import json
import math

import h5py
import numpy as np
import pytest

from kgp.errors import FormatError, SettingsMismatchError
from kgp.files.formats import ORACLE_FORMAT, ORACLE_PATH_KEYS, ORACLE_PATHS, ORACLE_PROBLEM_ARRAYS, ORACLE_PROBLEMS
from kgp.oracle.dataset import OracleRecord, OracleSettings, build_dataset, read_dataset, write_dataset
from kgp.oracle.journal import Journal, journal_path, read_journal


@pytest.fixture
def make_records():
    """Factory: ``n`` records in workspace ``name``, solved ones with random paths."""

    def factory(name: str, n: int, rng: np.random.Generator) -> list[OracleRecord]:
        out = []
        for i in range(n):
            solved = i % 3 != 2
            path = rng.uniform(-3, 3, (int(rng.integers(2, 6)), 6)) if solved else np.zeros((0, 6))
            out.append(
                OracleRecord(
                    workspace=name, index=i, seed=int(rng.integers(2**62)), start=rng.uniform(-3, 3, 6),
                    goal=rng.uniform(-3, 3, 6), split="test" if i == 0 else "train",
                    status="solved" if solved else "failed", planning_time_s=float(rng.uniform(0, 1)),
                    cost_ee_m=float(rng.uniform(0, 2)) if solved else math.nan,
                    cost_joint_rad=float(rng.uniform(0, 9)) if solved else math.nan, waypoints=path,
                )
            )
        return out

    return factory


def test_round_trip_keeps_every_value(tmp_path, shipped, make_records, rng):
    workspaces = {w.name: w for w in shipped[:2]}
    records = make_records("ws02", 4, rng) + make_records("ws01", 5, rng)
    settings = OracleSettings(time_limit_s=0.25, seed=5, robot="ur5e")
    write_dataset(tmp_path / "o.h5", build_dataset(settings, workspaces, records))
    data = read_dataset(tmp_path / "o.h5")
    assert data.settings == settings and data.attrs["format"] == ORACLE_FORMAT and data.human is None
    assert list(data.workspaces) == ["ws01", "ws02"] and data.workspaces["ws01"] == shipped[0]
    assert list(data.workspace) == ["ws01"] * 5 + ["ws02"] * 4  # workspace order, then index
    by_key = {r.key: r for r in records}
    for p, record in enumerate(data.records()):
        original = by_key[record.key]
        assert np.array_equal(record.start, original.start) and np.array_equal(record.goal, original.goal)
        assert np.array_equal(data.path(p), original.waypoints)
        assert record.status == original.status and record.seed == original.seed


def test_the_file_holds_the_arrays_kgp_formats_declares(tmp_path, shipped, make_records, rng):
    """/problems holds exactly the arrays of kgp.files.formats.ORACLE_PROBLEM_ARRAYS, each of its kind and shape,
    and /paths the two of ORACLE_PATH_KEYS: the key table the reader and writer share is the file's."""
    records = make_records("ws01", 7, rng)
    write_dataset(tmp_path / "o.h5", build_dataset(OracleSettings(robot="ur5e"), {"ws01": shipped[0]}, records))
    kinds = {"text": "OSU", "int": "i", "float": "f"}
    with h5py.File(tmp_path / "o.h5", "r") as f:
        problems = f[ORACLE_PROBLEMS]
        assert set(problems) == set(ORACLE_PROBLEM_ARRAYS)
        for key, (kind, shape) in ORACLE_PROBLEM_ARRAYS.items():
            assert problems[key].dtype.kind in kinds[kind] and problems[key].shape == (7, *shape), key
        offsets, waypoints = (f[ORACLE_PATHS][key] for key in ORACLE_PATH_KEYS)
        assert set(f[ORACLE_PATHS]) == set(ORACLE_PATH_KEYS) and offsets.dtype == np.int64 and offsets.shape == (8,)
        assert waypoints.dtype == np.float64 and waypoints.shape == (sum(len(r.waypoints) for r in records), 6)


def test_not_an_oracle_file_is_one_clear_error(tmp_path):
    (tmp_path / "junk.h5").write_bytes(b"not hdf5 at all")
    with pytest.raises(FormatError, match="not an HDF5 file"):
        read_dataset(tmp_path / "junk.h5")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f.attrs["format"] = "something/1"
    with pytest.raises(FormatError, match="expected 'kgp-oracle/1'"):
        read_dataset(tmp_path / "other.h5")


def test_truncated_file_is_a_format_error(tmp_path, shipped, make_records, rng):
    write_dataset(tmp_path / "o.h5", build_dataset(OracleSettings(robot="ur5e"), {"ws01": shipped[0]}, make_records("ws01", 3, rng)))
    data = (tmp_path / "o.h5").read_bytes()
    (tmp_path / "cut.h5").write_bytes(data[: len(data) // 2])
    with pytest.raises(FormatError):
        read_dataset(tmp_path / "cut.h5")


def test_journal_replays_and_ignores_a_torn_last_line(tmp_path, make_records, rng):
    settings = OracleSettings(seed=3, robot="ur5e")
    path = journal_path(tmp_path / "o.h5")
    journal = Journal(path, settings)
    records = make_records("ws01", 4, rng)
    for record in records:
        journal.append(record)
    journal.close()
    with open(path, "a") as handle:
        handle.write(json.dumps(records[0].to_json())[:40])  # killed mid-line
    read_settings, replayed = read_journal(path)
    assert read_settings == settings
    assert [r.key for r in replayed] == [r.key for r in records]
    assert all(np.array_equal(a.start, b.start) and np.array_equal(a.waypoints, b.waypoints) for a, b in zip(replayed, records))


def test_settings_mismatch_names_each_difference():
    with pytest.raises(SettingsMismatchError, match=r"time_limit_s 1.0 there, 2.0 now; seed 0 there, 4 now"):
        OracleSettings(robot="ur5e").check_same(OracleSettings(time_limit_s=2.0, seed=4, robot="ur5e"), "data/oracle.h5")
