"""What ``kgp adapt`` does: :class:`AdaptSettings`, validated where they enter the program, and what it reports."""

from __future__ import annotations

import math
from dataclasses import dataclass

from kgp.errors import InputError
from kgp.sampling.task_queries import check_queries

#: Default total budget [min]: issue #21 asks for at most 15 minutes on 2 cores.
DEFAULT_MINUTES = 15.0
#: Most minutes one adaptation may be given (a day).
MAX_MINUTES = 24 * 60.0
#: Share of the budget the oracle gets; training gets the rest, and whatever the oracle left unused.
ORACLE_SHARE = 0.6
#: The oracle's planner: ``kgp oracle``'s defaults (docs/oracle.md, "Stopping at convergence"):
#: RRT* until its best cost fell by at most 1% in 0.1 s, 0.5 s at most, then simplified.
ORACLE_PLANNER = "rrtstar"
ORACLE_TIME_S = 0.5
ORACLE_CONVERGE = "0.01:0.1"
#: The oracle's default query mode. Measured on a shelf cell (docs/results.md, "kgp adapt"): the same
#: 15 minutes with ``mixed`` queries gave half as many solved problems (RRT* solved a third of the
#: task-like ones in its 0.5 s on the loaded machine) and a model that solved fewer task-like queries
#: afterwards (67.5% against 91.5%) and fewer uniform ones (77.5% against 98%) than with ``uniform``.
DEFAULT_QUERIES = "uniform"
#: Most oracle problems (``--problems``): the oracle's own limit per workspace.
MAX_PROBLEMS = 100_000
#: Most training epochs (``--epochs``); without the option the budget ends the training well before.
MAX_EPOCHS = 1_000


@dataclass(frozen=True)
class AdaptSettings:
    """How long and how much to adapt.

    Attributes:
        minutes: the whole budget [min], oracle and training together, summed over the runs
            of one adaptation (an interrupted run that is resumed spends only what is left).
        oracle_share: share of ``minutes`` the oracle may use; training gets the rest.
        problems: most oracle problems; None: as many as the oracle's share allows.
        epochs: most training epochs; None: as many as the budget allows.
        seed: the oracle's problems and the training's split and shuffling.
        jobs: oracle worker processes (0: all cores).
        device: the training's torch device (``auto``, ``cpu``, ``cuda``).
        threads: torch CPU threads of the training (0: torch's default).
        queries: the oracle's query mode (:data:`kgp.sampling.task_queries.QUERY_MODES`); None: :data:`DEFAULT_QUERIES`.
    """

    minutes: float = DEFAULT_MINUTES
    oracle_share: float = ORACLE_SHARE
    problems: int | None = None
    epochs: int | None = None
    seed: int = 0
    jobs: int = 0
    device: str = "auto"
    threads: int = 0
    queries: str | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.minutes, (int, float)) and math.isfinite(self.minutes) and 0 < self.minutes <= MAX_MINUTES):
            raise InputError(f"--minutes must be a number of minutes in (0, {MAX_MINUTES:g}], got {self.minutes}")
        if not 0 < self.oracle_share < 1:
            raise InputError(f"the oracle's share of the budget must lie in (0, 1), got {self.oracle_share}")
        if self.problems is not None and not 1 <= self.problems <= MAX_PROBLEMS:
            raise InputError(f"--problems must be an integer in [1, {MAX_PROBLEMS}], got {self.problems}")
        if self.epochs is not None and not 1 <= self.epochs <= MAX_EPOCHS:
            raise InputError(f"--epochs must be an integer in [1, {MAX_EPOCHS}], got {self.epochs}")
        if not 0 <= self.seed < 2**32:
            raise InputError(f"--seed must be an integer in [0, {2**32 - 1}], got {self.seed}")
        if self.queries is not None:
            check_queries(self.queries)
        if self.jobs < 0 or self.threads < 0:
            raise InputError(f"--jobs and --threads must be >= 0, got {self.jobs} and {self.threads}")

    @property
    def budget_s(self) -> float:
        """The whole budget [s]."""
        return 60.0 * self.minutes

    @property
    def oracle_budget_s(self) -> float:
        """The oracle's part of the budget [s]."""
        return self.oracle_share * self.budget_s


@dataclass(frozen=True)
class AdaptProgress:
    """One report of a running adaptation (for a progress bar; the library prints nothing).

    Attributes:
        phase: ``"oracle"`` or ``"train"``.
        elapsed_s: seconds this phase has run, earlier runs of the same adaptation included.
        budget_s: seconds this phase may run (the training's: the whole budget less the oracle's time).
        done: oracle problems in the file, or training epochs finished.
        total: the cap on ``done`` (``--problems``, ``--epochs``), or None: the budget decides.
        solved: solved oracle problems in the file (0 in the training).
        loss: the running epoch's mean training loss (NaN in the oracle).
        batch: batches done of the running epoch, of ``batches`` (0 in the oracle).
    """

    phase: str
    elapsed_s: float
    budget_s: float
    done: int
    total: int | None
    solved: int = 0
    loss: float = math.nan
    batch: int = 0
    batches: int = 0
