"""The worker layer the oracle and the benchmark share: tasks out to processes, results back to one writer.

- :mod:`kgp.parallel.pool`: :func:`open_workers` (this process, a local ``spawn`` pool, or Ray
  tasks on a cluster), :func:`run_all` (a bounded window of tasks in flight, results in order
  of completion).
- :mod:`kgp.parallel.checkers`: each worker process's collision checkers, built once and kept,
  keyed by everything that changes what a checker answers.
- :mod:`kgp.parallel.payload`: :class:`WorkerPayload`, what every worker of a run holds (its workspaces,
  settings, :class:`Checking`, model and arm motion), one shape for the oracle, the benchmark and DAgger.
- :mod:`kgp.parallel.journal`: append-only JSON-lines journals (a header, one flushed line per
  finished task) that a rerun resumes from and that tolerate a torn last line.

Nothing here knows about problems, planners or files of a stage: the oracle
(:mod:`kgp.oracle.run`) and the benchmark (:mod:`kgp.bench.runner`) bring their tasks,
their worker setup and their journal lines.
"""
