"""The oracle stage: seeded problems, OMPL planning, the ``kgp-oracle/1`` HDF5 dataset.

- :mod:`kgp.oracle.problems`: seeded, reachable, non-trivial start/goal pairs.
- :mod:`kgp.oracle.dataset`: :class:`OracleDataset`, :func:`read_dataset`, :func:`write_dataset`.
- :mod:`kgp.oracle.journal`: the append-only journal that makes runs resumable.
- :mod:`kgp.oracle.run`: :func:`run_oracle`, the one writer; :mod:`kgp.oracle.tasks`: its workers' tasks
  (generation, planning with :func:`kgp.contract.ompl.plan_ompl`), run through :mod:`kgp.parallel`.
"""
