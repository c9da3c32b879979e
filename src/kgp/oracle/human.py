"""The worker's arm in the oracle: which motion a run samples, and at what time each problem sees it.

A run with ``--motion motion.csv`` gives every problem one pose of the arm:
the motion at a time drawn uniformly over the motion from the problem's own
seed (its own stream, so the start/goal draws are the ones a static run would
make). The arm is a fixed obstacle for that problem: start and goal must be
valid with it in place, RRT* plans around it and the path is re-validated
with it. The dataset stores the pose, the time and the motion itself, so the
file is self-contained and a resumed run can be held to the same motion.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, replace

import numpy as np

from kgp.human import HumanMotion, default_arm
from kgp.world.workspace import Workspace

#: Tag of the per-problem stream that draws the arm's time (0 and 1 are the problem's and the split's).
_HUMAN_STREAM = 2


def motion_sha256(motion: HumanMotion) -> str:
    """SHA-256 of the motion's times and joints (little-endian float64): equal motions, equal digests."""
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(motion.times, dtype="<f8").tobytes())
    digest.update(np.ascontiguousarray(motion.joints, dtype="<f8").tobytes())
    return digest.hexdigest()


@dataclass(frozen=True, eq=False)
class OracleMotion:
    """The motion an oracle run takes the arm's poses from.

    Attributes:
        motion: the joints over time.
        source: where it came from (the CSV path as given); informative only.
        sha256: :func:`motion_sha256` of ``motion``.
    """

    motion: HumanMotion
    source: str = ""
    sha256: str = ""

    def __post_init__(self) -> None:
        if not self.sha256:
            object.__setattr__(self, "sha256", motion_sha256(self.motion))

    def describe(self) -> str:
        """One line: source, samples, duration, the digest's start."""
        return f"{self.source or 'motion'} ({len(self.motion)} samples, {self.motion.duration:.1f} s, sha256 {self.sha256[:12]})"


def human_time(problem_seed: int, motion: HumanMotion) -> float:
    """The motion time [s] at which problem ``problem_seed`` sees the arm: uniform over the motion."""
    rng = np.random.default_rng(np.random.SeedSequence([problem_seed, _HUMAN_STREAM]))
    return float(motion.start + rng.random() * motion.duration)


def with_arm(workspace: Workspace) -> Workspace:
    """``workspace`` with a worker's arm: its own ``human:`` section, else :func:`kgp.human.default_arm`.

    The arm's ``motion`` path is dropped: the oracle file holds the motion
    itself, and a path would only dangle once the file moves.
    """
    arm = workspace.human if workspace.human is not None else default_arm(workspace)
    return replace(workspace, human=replace(arm, motion=None))
