"""The settings of a DAgger round (:class:`RoundSettings`) and their limits."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from kgp.errors import InputError, SettingsMismatchError, shown

#: The oracle planners a label may come from.
LABEL_PLANNERS = ("rrtconnect", "rrtstar")
#: Most rollouts of one round.
MAX_PROBLEMS = 1_000_000
#: Most labelled states per rollout.
MAX_STATES = 100


@dataclass(frozen=True)
class RoundSettings:
    """Everything that decides what a round computes; a round is only resumed with equal settings.

    Made by :func:`kgp.dagger.aggregate` from its arguments (their defaults are there, once); stored,
    in this field order, as the round's entry of the ``rounds`` attribute.

    Attributes:
        round: the round's number (1 for the first on an oracle file, previous + 1 after).
        planner: neural planner rolled out (a registry name, e.g. ``kg-b``).
        problems: train-split problems rolled out (all of them if fewer).
        states: most labelled states per rollout.
        label: oracle planner of the labels (``rrtconnect`` with simplification, or ``rrtstar``).
        time_limit_s: the label planner's budget per state [s] (solve; simplification as long again).
        rollout_time_s: the planner's time limit per rollout [s]; generous, so that the step
            budget ends a rollout and a resumed round finds the same states.
        seed: picks the problems and the repaired states; seeds OMPL once per worker.
        backend: collision backend of rollouts and labels (``fast`` or ``pybullet``); an entry written
            before the rename has it as ``checker``.
        data_sha256, model_sha256: SHA-256 of the input dataset and model files.
        data, model: those files as given (informative; the digests decide).
    """

    round: int
    planner: str
    problems: int
    states: int
    label: str
    time_limit_s: float
    rollout_time_s: float
    seed: int
    backend: str
    data_sha256: str
    model_sha256: str
    data: str
    model: str

    def __post_init__(self) -> None:
        from kgp.planner.registry import planner_names

        if self.planner not in planner_names(needs_model=True):  # rolled out through the network's observer
            raise InputError(f"--planner {shown(self.planner)} is not a neural planner; allowed: "
                             f"{', '.join(planner_names(needs_model=True))}")
        if self.label not in LABEL_PLANNERS:
            raise InputError(f"--label must be one of {', '.join(LABEL_PLANNERS)}, got {shown(self.label)}")
        if not 1 <= self.problems <= MAX_PROBLEMS:
            raise InputError(f"--problems must be an integer in [1, {MAX_PROBLEMS}], got {self.problems}")
        if not 1 <= self.states <= MAX_STATES:
            raise InputError(f"--states must be an integer in [1, {MAX_STATES}], got {self.states}")
        for name, value in (("--time", self.time_limit_s), ("--rollout-time", self.rollout_time_s)):
            if not (math.isfinite(value) and 0 < value <= 3600):
                raise InputError(f"{name} must be a number of seconds in (0, 3600], got {value}")
        if not 0 <= self.seed < 2**63:
            raise InputError(f"--seed must be a non-negative int64, got {self.seed}")

    def to_attrs(self) -> dict:
        return asdict(self)

    def check_same(self, there: dict, source: str) -> None:
        """Raise SettingsMismatchError naming every setting (the informative paths aside) that ``there`` differs in."""
        diffs = []
        for f in fields(self):
            if f.name in ("data", "model"):
                continue
            mine, theirs = getattr(self, f.name), there.get(f.name, there.get("checker") if f.name == "backend" else None)
            same = (isinstance(theirs, (int, float)) and math.isclose(mine, theirs, rel_tol=0, abs_tol=1e-12)
                    if isinstance(mine, float) else mine == theirs)
            if not same:
                shown_there = theirs[:12] if f.name.endswith("sha256") and isinstance(theirs, str) else theirs
                shown_now = mine[:12] if f.name.endswith("sha256") else mine
                diffs.append(f"{f.name} {shown_there!r} there, {shown_now!r} now")
        if diffs:
            raise SettingsMismatchError(f"{source} was made by another round ({'; '.join(diffs)}); rerun with its "
                                        "settings, data and model to resume it, or choose another --out")
