"""The adapt stage (``kgp adapt``): specialise a trained model to one fixed cell, after the train stage.

An adaptation runs the oracle on the cell (:mod:`kgp.adapt.oracle`: RRT* with the convergence stop,
on all cores, for the oracle's share of the budget), fine-tunes the model on those problems
(:mod:`kgp.adapt.tune`: ``kgp train --init`` for the rest of the budget) and writes the best epoch
as a normal ``kgp-model/1`` checkpoint with an ``adapted`` record (what it was adapted from, on
which cell). Its work folder ``<out>.adapt/`` (:mod:`kgp.adapt.work`) makes it resumable.

- :mod:`kgp.adapt.settings`: :class:`AdaptSettings` (the budget and its split), :class:`AdaptProgress`.
- :mod:`kgp.adapt.run`: :func:`adapt`, :class:`AdaptResult`.
"""

from kgp.adapt.run import AdaptResult, adapt
from kgp.adapt.settings import DEFAULT_MINUTES, AdaptProgress, AdaptSettings
from kgp.adapt.work import work_folder

__all__ = ["DEFAULT_MINUTES", "AdaptProgress", "AdaptResult", "AdaptSettings", "adapt", "work_folder"]
