"""Which collision-free configurations the arm can actually reach.

The free joint space of a table-mounted arm is not connected. With the
shoulder 0.16 m above a table whose edge is 0.15 m behind the base, the upper
arm can never point straight down, so configurations with the shoulder lift
beyond straight down (q2 > pi/2 within the [-pi, pi] limits: the upper arm
below the shoulder on the far side) form islands that no motion reaches from
the rest. A start/goal pair drawn from different islands has no solution at
all; an oracle or benchmark that drew such pairs would spend its whole time
budget on them and count planners' failures that are nobody's fault.

:class:`Roadmap` labels the free space's components with a seeded
probabilistic roadmap (k nearest neighbours in joint space, straight motions
checked at the checker's resolution, union-find), deterministic given its
seed. :meth:`Roadmap.reachable` says whether a configuration connects
straight to a node of the largest component. The test is conservative: a
reachable configuration in a narrow pocket with no straight line to any of
its nearest nodes is rejected, never the reverse.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from kgp.collision import CollisionChecker

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RoadmapConfig:
    """Size of the roadmap: ``nodes`` free samples, each tried against ``neighbours`` nearest."""

    nodes: int = 1000
    neighbours: int = 8
    seed: int = 0


class Roadmap:
    """Component labels of a workspace's free joint space (see the module docstring).

    Attributes:
        nodes: the roadmap's configurations [rad], (N, 6).
        labels: component label of each node, (N,).
        main: label of the largest component.
    """

    def __init__(self, checker: CollisionChecker, config: RoadmapConfig = RoadmapConfig()) -> None:
        self.checker = checker
        self.config = config
        rng = np.random.default_rng(config.seed)
        found: list[np.ndarray] = []
        while sum(len(f) for f in found) < config.nodes:
            batch = checker.robot.sample(rng, config.nodes)
            found.append(batch[checker.is_valid_batch(batch)])
        self.nodes = np.concatenate(found)[: config.nodes]
        n = len(self.nodes)
        distances = np.linalg.norm(self.nodes[:, None, :] - self.nodes[None, :, :], axis=-1)
        k = min(config.neighbours, n - 1)
        nearest = np.argsort(distances, axis=1)[:, 1 : k + 1]
        parent = np.arange(n)

        def find(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for i in range(n):
            for j in nearest[i]:
                ri, rj = find(i), find(int(j))
                if ri != rj and checker.is_motion_valid(self.nodes[i], self.nodes[j]):
                    parent[ri] = rj
        self.labels = np.array([find(i) for i in range(n)])
        values, counts = np.unique(self.labels, return_counts=True)
        self.main = int(values[np.argmax(counts)])
        self.main_share = float(counts.max() / n)
        log.info("roadmap of %s: %d nodes, %d components, largest %.1f%%", checker.workspace.name, n, len(values), 100 * self.main_share)

    def component_of(self, q, checker: CollisionChecker | None = None) -> int | None:
        """Label of the component ``q`` connects to straight, nearest nodes first; None if none.

        ``q`` and its connections are checked with ``checker`` (default: the roadmap's own), e.g.
        the roadmap's checker with the worker's arm at a pose (:meth:`CollisionChecker.with_human`).
        """
        checker = self.checker if checker is None else checker
        q = np.asarray(q, dtype=float)
        if not checker.is_valid(q):
            return None
        order = np.argsort(np.linalg.norm(self.nodes - q, axis=1))[: self.config.neighbours]
        for j in order:
            if checker.is_motion_valid(q, self.nodes[j]):
                return int(self.labels[j])
        return None

    def reachable(self, q, checker: CollisionChecker | None = None) -> bool:
        """Whether ``q`` is valid and connects straight to the largest component (checked with ``checker``,
        default the roadmap's own, as in :meth:`component_of`)."""
        return self.component_of(q, checker) == self.main
