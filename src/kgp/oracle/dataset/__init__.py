"""The oracle dataset: problems, their outcomes and paths, in one self-contained HDF5 file.

The layout is described in docs/formats.md ("Oracle dataset"); key names live in
:mod:`kgp.files.formats`. Paths are stored as the planner's (simplified) waypoints; consumers
densify them (:func:`kgp.robot.metrics.densify`) as needed. Files are always written whole and
atomically, so a reader never sees half of one.

- :mod:`~kgp.oracle.dataset.settings`: :class:`OracleSettings` (the root attributes).
- :mod:`~kgp.oracle.dataset.records`: :class:`OracleRecord`, :class:`OracleDataset`, :func:`build_dataset`.
- :mod:`~kgp.oracle.dataset.writer`: :func:`write_dataset`.
- :mod:`~kgp.oracle.dataset.reader`: :func:`read_dataset`, after :mod:`~kgp.oracle.dataset.probe`.
- :mod:`~kgp.oracle.dataset.invariants`: :func:`check_dataset`, what a file must satisfy.
"""

from kgp.oracle.dataset.invariants import SPLITS, STATUSES, check_dataset
from kgp.oracle.dataset.reader import read_dataset
from kgp.oracle.dataset.records import OracleDataset, OracleRecord, build_dataset
from kgp.oracle.dataset.settings import OracleSettings
from kgp.oracle.dataset.writer import write_dataset

__all__ = ["SPLITS", "STATUSES", "OracleDataset", "OracleRecord", "OracleSettings", "build_dataset", "check_dataset",
           "read_dataset", "write_dataset"]
