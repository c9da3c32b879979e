"""Everything needed to rebuild a network: :class:`ModelConfig`."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from kgp.errors import InputError
from kgp.learning.archs import ARCHS, DEFAULT_ARCH, Arch
from kgp.learning.graph import FeatureStats


@dataclass(frozen=True)
class ModelConfig:
    """Everything needed to rebuild a :class:`kgp.model.KGNet`.

    Attributes:
        arch: a key of :data:`ARCHS`.
        hidden: width of every graph-convolution layer.
        layers: number of graph-convolution layers (K in the paper).
        step: largest joint-space step [rad] between consecutive training targets.
        robot: the robot the network is for (:attr:`kgp.robot.Robot.name`); None only in what a training run is
            asked for, which takes its dataset's robot (:func:`kgp.train.train`): a network
            (:class:`kgp.model.KGNet`) refuses None, so no network assumes a robot.
        obstacle_mean: mean obstacle corner position [m] (feature normalisation).
        obstacle_std: its per-axis standard deviation [m].
        human_nodes: human-arm joint nodes per graph (4 for a model trained with the
            worker's arm, 0 without); :meth:`kgp.model.KGNet.predict` then needs (refuses) ``human``.
    """

    arch: str = DEFAULT_ARCH
    hidden: int = 64
    layers: int = 3
    step: float = 0.3
    robot: str | None = None
    obstacle_mean: tuple[float, float, float] = (0.0, 0.0, 0.0)
    obstacle_std: tuple[float, float, float] = (1.0, 1.0, 1.0)
    human_nodes: int = 0

    def __post_init__(self) -> None:
        if self.arch not in ARCHS:
            raise InputError(f"unknown arch {self.arch!r}; allowed: {', '.join(ARCHS)}")
        if self.hidden < 1 or self.layers < 1:
            raise InputError("hidden and layers must be >= 1")
        if not (self.step > 0 and math.isfinite(self.step)):
            raise InputError(f"step must be a positive number of radians, got {self.step}")
        if isinstance(self.human_nodes, bool) or not isinstance(self.human_nodes, int) or self.human_nodes < 0:
            raise InputError(f"human_nodes must be an integer >= 0, got {self.human_nodes!r}")
        if self.robot is not None and not isinstance(self.robot, str):
            raise InputError(f"robot must be a robot's name or None, got {type(self.robot).__name__}")
        object.__setattr__(self, "obstacle_mean", tuple(float(v) for v in self.obstacle_mean))
        object.__setattr__(self, "obstacle_std", tuple(float(v) for v in self.obstacle_std))

    @property
    def stats(self) -> FeatureStats:
        return FeatureStats(self.obstacle_mean, self.obstacle_std)

    @property
    def spec(self) -> Arch:
        return ARCHS[self.arch]

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["obstacle_mean"] = list(self.obstacle_mean)
        out["obstacle_std"] = list(self.obstacle_std)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ModelConfig:
        known = {f for f in cls.__dataclass_fields__}
        return cls(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in data.items() if k in known})
