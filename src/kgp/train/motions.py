"""Oracle motions as training samples (:class:`MotionSet`), and which of them train and which validate.

A motion ``theta_0 .. theta_T`` (a resampled oracle path, :mod:`kgp.train.targets`) gives T
samples ``(theta_t, goal, workspace) -> theta_{t+1}``. A seeded share of the *train* split is
held out for validation; the test split is never read past its labels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kgp.errors import InputError
from kgp.learning.distances import obstacle_arrays
from kgp.learning.graph import CORNERS
from kgp.train.targets import RESAMPLINGS
from kgp.world.arm import HumanArm


@dataclass(frozen=True)
class MotionSet:
    """Oracle motions as training samples.

    Attributes:
        current: (S, 6) input states [rad].
        target: (S, 6) next states [rad].
        goal: (S, 6) [rad].
        workspace: (S,) int index into ``corners``.
        offsets: (M + 1,) samples of motion m are ``offsets[m]:offsets[m+1]``.
        problem: (M,) index of each motion's problem in the dataset.
        parent: (M,) the full motion each motion was cut from (itself for a full one).
        corners: (W, K, 8, 3) [m], padded; box_mask: (W, K) bool.
        boxes: per workspace (base, centre, rotation, half-extents, mask, kind), as
            :func:`kgp.learning.distances.obstacle_arrays` gives them (boxes, cylinders, spheres), for the clearance penalty.
        human_radii: (W, 3) [m] capsule radii of each workspace's worker (its ``human``
            section, else the default arm's), for the clearance penalty.
        human: (S, H, 3) [m] the worker's arm joints of each sample, or None (a static dataset).
    """

    current: np.ndarray
    target: np.ndarray
    goal: np.ndarray
    workspace: np.ndarray
    offsets: np.ndarray
    problem: np.ndarray
    parent: np.ndarray
    corners: np.ndarray
    box_mask: np.ndarray
    boxes: tuple
    human_radii: np.ndarray
    human: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.problem)

    @property
    def full(self) -> int:
        """Number of full motions (they come first; prefixes follow)."""
        return int(np.count_nonzero(self.parent == np.arange(len(self))))

    def samples(self, motions: np.ndarray) -> np.ndarray:
        """Sample indices of the given motions, concatenated."""
        starts, ends = self.offsets[motions], self.offsets[motions + 1]
        return np.concatenate([np.arange(a, b) for a, b in zip(starts, ends)]) if len(motions) else np.zeros(0, int)


def motion_set(dataset, step: float, reverse: bool = False, subgoals: int = 0, seed: int = 0,
               resampling: str = "arc") -> MotionSet:
    """Resample the dataset's solved *train-split* paths into samples (``resampling``: see :class:`kgp.train.TrainConfig`).

    With ``reverse``, motions ``M .. 2M-1`` are motions ``0 .. M-1`` played backwards.
    With ``subgoals`` (see :class:`kgp.train.TrainConfig`), each of those full motions of at
    least two steps is followed, after all full motions, by that many prefixes cut
    at a seeded random intermediate state; ``parent`` says which motion each came from.
    """
    names = list(dataset.workspaces)
    corners, box_mask = _padded_corners([dataset.workspaces[name] for name in names])
    index = {name: i for i, name in enumerate(names)}
    resampled, parents = _motions(dataset, RESAMPLINGS[resampling], step, reverse, subgoals, seed)
    current, target, goal, ws, human, offsets, problems = [], [], [], [], [], [0], []
    for p, states in resampled:
        n = len(states) - 1
        current.append(states[:-1])
        target.append(states[1:])
        goal.append(np.broadcast_to(states[-1], (n, 6)))
        ws.append(np.full(n, index[str(dataset.workspace[p])]))
        if dataset.human is not None:
            human.append(np.broadcast_to(dataset.human[p], (n,) + dataset.human[p].shape))
        offsets.append(offsets[-1] + n)
        problems.append(p)
    if not problems:
        raise InputError("the dataset holds no solved train-split motion to learn from")
    return MotionSet(
        current=np.concatenate(current),
        target=np.concatenate(target),
        goal=np.concatenate(goal),
        workspace=np.concatenate(ws),
        offsets=np.asarray(offsets),
        problem=np.asarray(problems),
        corners=corners,
        box_mask=box_mask,
        human=np.concatenate(human) if human else None,
        parent=np.asarray(parents),
        boxes=obstacle_arrays(dataset.workspaces[name] for name in names),
        human_radii=np.array([(dataset.workspaces[n].human or HumanArm(shoulder=(0.0, 0.0, 0.0))).radii for n in names],
                             dtype=float).reshape(len(names), 3),
    )


def _padded_corners(workspaces: list) -> tuple[np.ndarray, np.ndarray]:
    """Every workspace's box corners, padded: (W, K, 8, 3) [m] and the mask of real boxes (W, K)."""
    kmax = max((len(ws.obstacles) for ws in workspaces), default=0)
    corners = np.zeros((len(workspaces), kmax, CORNERS, 3))
    box_mask = np.zeros((len(workspaces), kmax), dtype=bool)
    for i, workspace in enumerate(workspaces):
        c = workspace.corners()
        corners[i, : len(c)] = c
        box_mask[i, : len(c)] = True
    return corners, box_mask


def _motions(dataset, cut, step: float, reverse: bool, subgoals: int, seed: int) -> tuple[list, list[int]]:
    """([(problem, states (n, 6) [rad])] of the solved train-split paths resampled by ``cut``, then
    reversed, then prefixes; the full motion each was cut from)."""
    chosen = np.flatnonzero((dataset.split == "train") & (dataset.status == "solved"))
    resampled = [(p, cut(dataset.path(p), step)) for p in chosen]
    resampled = [(p, states) for p, states in resampled if len(states) >= 2]
    if reverse:
        resampled += [(p, states[::-1].copy()) for p, states in resampled]
    parents = list(range(len(resampled)))
    if subgoals:
        rng = np.random.default_rng([seed, 11])
        for i in range(len(resampled)):
            p, states = resampled[i]
            if len(states) < 3:
                continue
            for k in rng.integers(1, len(states) - 1, size=subgoals):  # cut at state k, 1 <= k <= n - 1
                resampled.append((p, states[: k + 1]))
                parents.append(i)
    return resampled, parents


def split_motions(count: int, val_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(train, validation) motion indices, seeded independently of the shuffling."""
    order = np.random.default_rng([seed, 7]).permutation(count)
    n_val = min(count - 1, max(1, round(val_fraction * count))) if count > 1 else 0
    return np.sort(order[n_val:]), np.sort(order[:n_val])


def training_motions(data: MotionSet, val_fraction: float, seed: int, reverse: bool) -> tuple[np.ndarray, np.ndarray]:
    """(train, validation) motion indices of ``data`` (made by :func:`motion_set` with ``reverse``).

    The problems held out stay out in both directions and with their prefixes; validation
    runs on the held-out problems' full forward motions only.
    """
    forward = data.full // 2 if reverse else data.full
    train_idx, val_idx = split_motions(forward, val_fraction, seed)
    if reverse:
        train_idx = np.concatenate([train_idx, train_idx + forward])
    if len(data) > data.full:  # prefixes (subgoals) of the training motions only
        cut = np.arange(data.full, len(data))
        train_idx = np.concatenate([train_idx, cut[np.isin(data.parent[cut], train_idx)]])
    return train_idx, val_idx
