"""How to train: :class:`TrainConfig`, validated where it enters the program."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from kgp.errors import InputError
from kgp.train.targets import RESAMPLINGS

#: Learning-rate schedules (``TrainConfig.schedule``).
SCHEDULES = ("constant", "cosine")
#: The settings a resumed run must share with the run it continues (only ``epochs``, ``device``
#: and ``threads`` may differ). ``resampling`` changes the targets themselves; a checkpoint
#: written before the option existed reads as ``arc``, the only resampling there was.
RESUME_KEYS = ("batch_size", "lr", "val_fraction", "seed", "reverse", "subgoals", "noise", "schedule", "clearance",
               "clearance_margin", "self_clearance", "resampling", "clearance_relative")


@dataclass(frozen=True)
class TrainConfig:
    """How to train (the model's own shape is a :class:`kgp.model.ModelConfig`).

    Attributes:
        epochs: total epochs of the run (a resumed run continues up to this).
        batch_size: motions per batch.
        lr: Adam learning rate.
        val_fraction: share of train-split motions held out for validation.
        seed: seeds initialisation, the validation split and the shuffling.
        device: ``auto`` | ``cpu`` | ``cuda``.
        threads: torch intra-op threads (0 keeps torch's default).
        reverse: also learn every training motion backwards (goal to start): the
            bi-directional planner's backward branch plans exactly such motions.
            Validation stays on the held-out motions' forward direction.
        subgoals: also learn this many prefixes of every training motion (each
            direction), each ending at a random intermediate state that is then its
            goal. A prefix of an oracle path is a good path to its own end, and the
            bi-directional planner aims each branch at the other's frontier, which
            is such an intermediate configuration, not at a problem's goal.
        noise: standard deviation [rad] of Gaussian noise added to every training
            input state, per joint, drawn afresh each epoch; the target stays the
            path's next state, so the network learns to steer back onto the path
            from where its own errors put it (0: off).
        schedule: learning-rate schedule over ``epochs``: ``constant`` or ``cosine``
            (from ``lr`` down to 0 by the last epoch; a function of the epoch, so a
            resumed run follows it exactly).
        clearance: weight [1/m^2 per rad^2] of the clearance penalty on every predicted
            configuration (:mod:`kgp.learning.clearance`): how deep the robot's collision
            spheres come within ``clearance_margin`` of a box; 0: the paper's loss alone.
        clearance_margin: the clearance [m] below which the penalty starts.
        clearance_relative: measure each prediction's penalty against its own target's: only
            what the prediction adds over the label, ``relu(penalty(pred) - penalty(target))``.
            A label that passes a board closer than the margin (a DAgger label out of a pocket)
            then costs nothing where the prediction follows it; False: the penalty itself.
        self_clearance: weight of the self-collision penalty
            (:func:`kgp.learning.clearance.self_penetration`, no margin) on every prediction; 0: off.
        resampling: how an oracle path becomes targets: ``arc`` (equal arc length over the
            whole path, :func:`kgp.train.targets.resample`; its chords cut the path's corners, a
            few through a box) or ``vertices`` (each segment on its own,
            :func:`kgp.train.targets.resample_keeping_vertices`: every target and every motion
            between targets lies on the oracle's checked path).
    """

    epochs: int = 30
    batch_size: int = 32
    lr: float = 1e-3
    val_fraction: float = 0.1
    seed: int = 0
    device: str = "auto"
    threads: int = 0
    reverse: bool = False
    subgoals: int = 0
    noise: float = 0.0
    schedule: str = "constant"
    clearance: float = 0.0
    clearance_margin: float = 0.02
    self_clearance: float = 0.0
    resampling: str = "arc"
    clearance_relative: bool = False

    def __post_init__(self) -> None:
        if self.resampling not in RESAMPLINGS:
            raise InputError(f"--resampling must be one of {', '.join(RESAMPLINGS)}, got {self.resampling!r}")
        if self.epochs < 1 or self.batch_size < 1:
            raise InputError("--epochs and --batch-size must be >= 1")
        if isinstance(self.subgoals, bool) or not isinstance(self.subgoals, int) or not 0 <= self.subgoals <= 100:
            raise InputError(f"--subgoals must be an integer in [0, 100], got {self.subgoals!r}")
        if not (0.0 <= self.noise <= 1.0):
            raise InputError(f"--noise must lie in [0, 1] rad, got {self.noise}")
        if not (0.0 <= self.clearance <= 1e6):
            raise InputError(f"--clearance must lie in [0, 1e6], got {self.clearance}")
        if not (0.0 <= self.self_clearance <= 1e6):
            raise InputError(f"--self-clearance must lie in [0, 1e6], got {self.self_clearance}")
        if not (0.0 <= self.clearance_margin <= 0.2):
            raise InputError(f"--clearance-margin must lie in [0, 0.2] m, got {self.clearance_margin}")
        if self.schedule not in SCHEDULES:
            raise InputError(f"--schedule must be one of {', '.join(SCHEDULES)}, got {self.schedule!r}")
        if not (self.lr > 0 and math.isfinite(self.lr)):
            raise InputError(f"--lr must be a positive number, got {self.lr}")
        if not (0.0 < self.val_fraction < 1.0):
            raise InputError(f"the validation fraction must lie in (0, 1), got {self.val_fraction}")
        if self.device not in ("auto", "cpu", "cuda"):
            raise InputError(f"--device must be auto, cpu or cuda, got {self.device!r}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def lr_at(self, epoch: int) -> float:
        """The learning rate of ``epoch`` (1-based)."""
        if self.schedule == "cosine":
            return self.lr * 0.5 * (1.0 + math.cos(math.pi * (epoch - 1) / self.epochs))
        return self.lr
