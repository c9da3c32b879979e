"""The motion generator (KG-Planner Sec. IV-B): stacked graph convolutions, a sum
read-out over all nodes and an output layer to the next configuration.

Architectures are named variants in :data:`kgp.learning.archs.ARCHS` (picked by name, not by an
if-chain); ``paper`` is the paper's network, the others are measured in docs/model.md.

- :mod:`~kgp.model.config`: :class:`ModelConfig`, everything needed to rebuild a network.
- :mod:`~kgp.model.layers`: :class:`GraphConvolution` (Eq. (2)), its normalisation in closed form, :func:`straight_step`.
- :mod:`~kgp.model.net`: :class:`KGNet`: the dense reference, the grouped path of training, :meth:`KGNet.predict`.
- :mod:`~kgp.model.memory`: what ``predict`` keeps between a planner's calls.
- :mod:`~kgp.model.inference`: ``predict``'s per-step computation without torch (one numba call; torch is the reference).
- :mod:`~kgp.model.checkpoint`: ``kgp-model/1`` files: :func:`save_checkpoint`, :func:`load_checkpoint`, :func:`load_model`.
"""

from kgp.model.checkpoint import (
    MAX_HIDDEN,
    MAX_LAYERS,
    load_checkpoint,
    load_model,
    model_from_checkpoint,
    save_checkpoint,
    sha256_file,
)
from kgp.model.config import ModelConfig
from kgp.model.layers import GraphConvolution, straight_step
from kgp.model.net import KGNet

__all__ = ["MAX_HIDDEN", "MAX_LAYERS", "GraphConvolution", "KGNet", "ModelConfig", "load_checkpoint", "load_model", "model_from_checkpoint", "save_checkpoint", "sha256_file", "straight_step"]
