"""Training the motion generator on oracle motions (KG-Planner Sec. IV-C).

Each solved train-split oracle path is resampled at equal joint-space arc length
so that consecutive states are at most ``step`` [rad] apart (Euclidean, hence
also per joint). A motion ``theta_0 .. theta_T`` gives T samples
``(theta_t, goal, workspace) -> theta_{t+1}``. The loss is the paper's:

    l = 1/N_p * sum_p sum_t || theta_{p,t+1} - theta_hat_{p,t+1} ||^2

with batches built from whole motions. A seeded share of the *train* split is
held out for validation; the test split is never read past its labels.

Every epoch writes ``last.pt`` (and ``best.pt`` on a validation improvement),
``train_log.csv`` and ``loss.png`` in the run folder, all atomically. A resumed
run restores the model, optimizer and both random streams, so it ends bit for
bit where an uninterrupted run would.
"""

from __future__ import annotations

import csv
import io
import logging
import math
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
import torch

from kgp._io import atomic_path, atomic_write_text
from kgp.clearance import box_arrays, human_penetration, penetration, self_penetration
from kgp.errors import FormatError, InputError, SettingsMismatchError
from kgp.graph import CORNERS, JOINTS, FeatureStats, node_mask
from kgp.human import HumanArm
from kgp.model import KGNet, ModelConfig, load_checkpoint, save_checkpoint, sha256_file

log = logging.getLogger(__name__)

#: File names inside a run folder.
LAST, BEST, LOG_CSV, LOSS_PNG = "last.pt", "best.pt", "train_log.csv", "loss.png"
#: Learning-rate schedules (``TrainConfig.schedule``).
SCHEDULES = ("constant", "cosine")
LOG_COLUMNS = ("epoch", "train_loss", "val_loss", "val_step_error_rad", "motions", "samples", "seconds", "lr",
               "val_clearance_m2", "val_objective")


@dataclass(frozen=True)
class TrainConfig:
    """How to train (the model's own shape is a :class:`ModelConfig`).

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
            configuration (:mod:`kgp.clearance`): how deep the robot's collision
            spheres come within ``clearance_margin`` of a box; 0: the paper's loss alone.
        clearance_margin: the clearance [m] below which the penalty starts.
        self_clearance: weight of the self-collision penalty
            (:func:`kgp.clearance.self_penetration`, no margin) on every prediction; 0: off.
        resampling: how an oracle path becomes targets: ``arc`` (equal arc length over the
            whole path, :func:`resample`; its chords cut the path's corners, a few through a
            box) or ``vertices`` (each segment on its own, :func:`resample_keeping_vertices`:
            every target and every motion between targets lies on the oracle's checked path).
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


def resample_keeping_vertices(path: np.ndarray, step: float) -> np.ndarray:
    """States along the polyline ``path`` (n, 6) [rad] with every vertex kept.

    Each segment is cut on its own into ceil(length / step) equal pieces, so every
    state and every straight motion between consecutive states lies on the path
    itself (which the oracle checked), where :func:`resample`'s chords cut the
    corners. Returns (m + 1, 6), m >= number of non-zero segments, the path's ends
    bit for bit, consecutive states at most ``step`` apart.
    """
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if len(path) < 2:
        return path.copy()
    out = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        length = float(np.linalg.norm(b - a))
        if length <= 0:
            continue
        pieces = max(1, math.ceil(length / step - 1e-9))
        t = np.linspace(0.0, 1.0, pieces + 1)[1:, None]
        states = a + t * (b - a)
        states[-1] = b
        out.append(states)
    if len(out) == 1:
        return path[[0, -1]].copy()
    return np.concatenate(out)


def resample(path: np.ndarray, step: float) -> np.ndarray:
    """States at equal arc length along the polyline ``path`` (n, 6) [rad].

    Returns (m + 1, 6) with m = ceil(length / step) >= 1 (when the path has
    any length), first and last states equal to the path's ends, and every
    consecutive pair at most ``step`` apart (chord <= arc).
    """
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if len(path) < 2:
        return path.copy()
    lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(lengths)])
    total = cumulative[-1]
    if total <= 0:
        return path[[0, -1]].copy()
    pieces = max(1, math.ceil(total / step - 1e-9))
    s = np.linspace(0.0, total, pieces + 1)
    out = np.stack([np.interp(s, cumulative, path[:, j]) for j in range(path.shape[1])], axis=1)
    out[0], out[-1] = path[0], path[-1]
    return out


#: Target resampling by name (:attr:`TrainConfig.resampling`).
RESAMPLINGS = {"arc": resample, "vertices": resample_keeping_vertices}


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
        corners: (W, K, 8, 3) [m], padded; box_mask: (W, K) bool.
        human: (S, H, 3) [m] or None.
        parent: (M,) the full motion each motion was cut from (itself for a full one);
            ``None`` means every motion is full.
        boxes: per workspace (base, centre, rotation, half-extents, mask), as
            :func:`kgp.clearance.box_arrays` gives them, for the clearance penalty.
        human_radii: (W, 3) [m] capsule radii of each workspace's worker (its ``human``
            section, else the default arm's), for the clearance penalty.
    """

    current: np.ndarray
    target: np.ndarray
    goal: np.ndarray
    workspace: np.ndarray
    offsets: np.ndarray
    problem: np.ndarray
    corners: np.ndarray
    box_mask: np.ndarray
    human: np.ndarray | None = None
    parent: np.ndarray | None = None
    boxes: tuple | None = None
    human_radii: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.problem)

    @property
    def full(self) -> int:
        """Number of full motions (they come first; prefixes follow)."""
        return len(self) if self.parent is None else int(np.count_nonzero(self.parent == np.arange(len(self))))

    def samples(self, motions: np.ndarray) -> np.ndarray:
        """Sample indices of the given motions, concatenated."""
        starts, ends = self.offsets[motions], self.offsets[motions + 1]
        return np.concatenate([np.arange(a, b) for a, b in zip(starts, ends)]) if len(motions) else np.zeros(0, int)


def motion_set(dataset, step: float, reverse: bool = False, subgoals: int = 0, seed: int = 0,
               resampling: str = "arc") -> MotionSet:
    """Resample the dataset's solved *train-split* paths into samples (``resampling``: see :class:`TrainConfig`).

    With ``reverse``, motions ``M .. 2M-1`` are motions ``0 .. M-1`` played backwards.
    With ``subgoals`` (see :class:`TrainConfig`), each of those full motions of at
    least two steps is followed, after all full motions, by that many prefixes cut
    at a seeded random intermediate state; ``parent`` says which motion each came from.
    """
    names = list(dataset.workspaces)
    kmax = max((len(ws.obstacles) for ws in dataset.workspaces.values()), default=0)
    corners = np.zeros((len(names), kmax, CORNERS, 3))
    box_mask = np.zeros((len(names), kmax), dtype=bool)
    for i, name in enumerate(names):
        c = dataset.workspaces[name].corners()
        corners[i, : len(c)] = c
        box_mask[i, : len(c)] = True
    index = {name: i for i, name in enumerate(names)}
    chosen = np.flatnonzero((dataset.split == "train") & (dataset.status == "solved"))
    current, target, goal, ws, human, offsets, problems = [], [], [], [], [], [0], []
    cut = RESAMPLINGS[resampling]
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
        boxes=box_arrays(dataset.workspaces[name] for name in names),
        human_radii=np.array([(dataset.workspaces[n].human or HumanArm(shoulder=(0.0, 0.0, 0.0))).radii for n in names],
                             dtype=float).reshape(len(names), 3),
    )


def split_motions(count: int, val_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(train, validation) motion indices, seeded independently of the shuffling."""
    order = np.random.default_rng([seed, 7]).permutation(count)
    n_val = min(count - 1, max(1, round(val_fraction * count))) if count > 1 else 0
    return np.sort(order[n_val:]), np.sort(order[:n_val])


class _Tensors:
    """A MotionSet on a device, with each workspace's node mask precomputed."""

    def __init__(self, data: MotionSet, model: KGNet, device: torch.device) -> None:
        f32 = torch.float32
        self.model = model
        self.current = torch.as_tensor(data.current, dtype=f32, device=device)
        self.target = torch.as_tensor(data.target, dtype=f32, device=device)
        self.goal = torch.as_tensor(data.goal, dtype=f32, device=device)
        self.workspace = torch.as_tensor(data.workspace, dtype=torch.long, device=device)
        self.human = None if data.human is None else torch.as_tensor(data.human, dtype=f32, device=device)
        humans = 0 if data.human is None else data.human.shape[1]
        mask = torch.as_tensor(data.box_mask)
        self.corners = torch.as_tensor(data.corners, dtype=f32, device=device)
        self.nodes = node_mask(mask, humans).to(device)
        self.offsets = data.offsets
        self.human_radii = torch.as_tensor(data.human_radii, dtype=f32, device=device)
        self.boxes = None if data.boxes is None else tuple(
            torch.as_tensor(a, dtype=torch.bool if a.dtype == bool else f32, device=device) for a in data.boxes
        )

    def forward(self, motions: np.ndarray, noise: float = 0.0) -> tuple[torch.Tensor, torch.Tensor]:
        """(predicted next states (S, 6), sample indices (S,)) for the given motions' samples.

        Obstacle / human node embeddings are computed once per motion (they do not
        depend on the joints), see :meth:`KGNet.propagate_grouped`. ``noise`` [rad]:
        Gaussian noise on the input states (torch's seeded generator).
        """
        device = self.current.device
        starts, ends = self.offsets[motions], self.offsets[motions + 1]
        idx = torch.as_tensor(np.concatenate([np.arange(a, b) for a, b in zip(starts, ends)]), dtype=torch.long, device=device)
        group = torch.as_tensor(np.repeat(np.arange(len(motions)), ends - starts), dtype=torch.long, device=device)
        first = torch.as_tensor(starts, dtype=torch.long, device=device)
        ws = self.workspace[first]
        human = None if self.human is None else self.human[first]
        zeros = self.current.new_zeros(len(motions), 6)
        shared = self.model.features(zeros, zeros, self.corners[ws], human)[:, 2 * JOINTS :]
        current, goal = self.current[idx], self.goal[idx]
        if noise > 0:
            current = current + noise * torch.randn(current.shape, dtype=current.dtype).to(device)
        own = self.model.features(current, goal, self.corners.new_zeros(len(idx), 0, CORNERS, 3))
        return self.model.propagate_grouped(own, shared, self.nodes[ws][:, 2 * JOINTS :], group, current, goal), idx

    def squared_error(self, motions: np.ndarray, noise: float = 0.0, clearance: float = 0.0,
                      margin: float = 0.02, self_clearance: float = 0.0) -> torch.Tensor:
        """Per-sample squared error ||theta - theta_hat||^2 of the given motions' samples, (S,),
        plus ``clearance`` times each prediction's clearance penalty (:meth:`penalty`)."""
        pred, idx = self.forward(motions, noise)
        error = ((pred - self.target[idx]) ** 2).sum(dim=1)
        if clearance > 0:
            error = error + clearance * self.penalty(pred, idx, margin)
        if self_clearance > 0:
            error = error + self_clearance * self_penetration(pred)
        return error

    def penalty(self, pred: torch.Tensor, idx: torch.Tensor, margin: float) -> torch.Tensor:
        """The clearance penalty [m^2] (:func:`kgp.clearance.penetration`) of predictions (S, 6) of samples ``idx``, (S,)."""
        base, centre, rotation, half, mask = (a[self.workspace[idx]] for a in self.boxes)
        value = penetration(pred, base, centre, rotation, half, mask, margin)
        if self.human is not None:
            value = value + human_penetration(pred, base, self.human[idx], self.human_radii[self.workspace[idx]], margin)
        return value


@dataclass(frozen=True)
class EpochRecord:
    """One row of train_log.csv."""

    epoch: int
    train_loss: float
    val_loss: float
    val_step_error_rad: float
    motions: int
    samples: int
    seconds: float
    lr: float
    val_clearance_m2: float = math.nan
    val_objective: float = math.nan


@dataclass(frozen=True)
class TrainResult:
    """What a run produced.

    Attributes:
        run_dir: the run folder.
        history: every epoch so far (also those of a resumed run's earlier part).
        best_val_loss: the lowest validation objective (the paper's loss, plus the
            weighted clearance penalty when training with one).
        motions_per_s: throughput of this invocation's epochs: train motions per second of
            training and validation (checkpoint and plot writing excluded).
    """

    run_dir: Path
    history: tuple[EpochRecord, ...]
    best_val_loss: float
    motions_per_s: float


def resolve_device(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise InputError("--device cuda was asked for, but torch sees no CUDA device; use --device cpu or auto")
    return torch.device(name)


def _numpy_state(rng: np.random.Generator) -> dict[str, Any]:
    """The generator state with its 128-bit integers as strings (weights_only-safe)."""
    state = rng.bit_generator.state
    return {
        "bit_generator": state["bit_generator"],
        "state": str(state["state"]["state"]),
        "inc": str(state["state"]["inc"]),
        "has_uint32": int(state["has_uint32"]),
        "uinteger": int(state["uinteger"]),
    }


def _restore_numpy(rng: np.random.Generator, saved: dict[str, Any]) -> None:
    rng.bit_generator.state = {
        "bit_generator": saved["bit_generator"],
        "state": {"state": int(saved["state"]), "inc": int(saved["inc"])},
        "has_uint32": int(saved["has_uint32"]),
        "uinteger": int(saved["uinteger"]),
    }


def write_log(run_dir: Path, history: list[EpochRecord]) -> None:
    """train_log.csv (rewritten whole, atomically) and loss.png."""
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(LOG_COLUMNS)
    for row in history:
        writer.writerow([getattr(row, c) if isinstance(getattr(row, c), int) else f"{getattr(row, c):.6g}" for c in LOG_COLUMNS])
    atomic_write_text(run_dir / LOG_CSV, buffer.getvalue())
    plot_losses(history, run_dir / LOSS_PNG)


def plot_losses(history: list[EpochRecord], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    figure = Figure(figsize=(6, 4), dpi=100)
    axes = figure.add_subplot()
    epochs = [r.epoch for r in history]
    axes.plot(epochs, [r.train_loss for r in history], marker="o", label="train")
    axes.plot(epochs, [r.val_loss for r in history], marker="o", label="validation")
    axes.set_xlabel("epoch")
    axes.xaxis.set_major_locator(MaxNLocator(integer=True))
    axes.set_ylabel("loss per motion [rad²]")
    axes.set_title("sum over a motion's steps of ||error||², mean over motions", fontsize=9)
    if all(r.train_loss > 0 and r.val_loss > 0 for r in history):
        axes.set_yscale("log")
    axes.grid(True, alpha=0.3)
    axes.legend()
    figure.tight_layout()
    with atomic_path(path) as tmp:
        figure.savefig(tmp, format="png")


def train(
    data_path: str | os.PathLike,
    run_dir: str | os.PathLike,
    model_config: ModelConfig,
    config: TrainConfig = TrainConfig(),
    resume: bool = False,
    force: bool = False,
    progress: Callable[[str, int, int, float], None] | None = None,
    command: str = "",
    init: str | os.PathLike | None = None,
) -> TrainResult:
    """Train (or resume) a run.

    Args:
        data_path: a ``kgp-oracle/1`` dataset.
        run_dir: the run folder (created).
        model_config: the network; its feature statistics are replaced by the
            training motions' own and ``human_nodes`` by the dataset's (4 with
            ``/problems/human``, else 0). Ignored on resume (the checkpoint's is used).
        config: training settings. On resume only ``epochs`` and ``device`` may differ.
        resume: continue from ``run_dir/last.pt``.
        force: start afresh even if ``run_dir`` already holds a run.
        command: the command line that started the run, stored in every checkpoint.
        init: a checkpoint to start from (fine-tuning, e.g. after a DAgger round): its network
            (``ModelConfig``, feature statistics included, and weights) replaces ``model_config``;
            the optimizer, the epochs and the random streams start afresh. Stored in every
            checkpoint as ``init`` (path and sha256). Not with ``resume`` (the run's own last.pt).
        progress: called as ``progress(phase, done, total, loss)`` for every batch
            (phase ``"epoch N/M"``) so a CLI can draw a bar.

    Raises:
        FormatError: bad dataset or checkpoint. SettingsMismatchError: resuming with
            other settings or another dataset.
    """
    from kgp.oracle.dataset import read_dataset

    data_path = Path(data_path)
    run_dir = Path(run_dir)
    dataset = read_dataset(data_path)
    robot = dataset.settings.robot
    digest = sha256_file(data_path)
    device = resolve_device(config.device)
    if config.threads:
        torch.set_num_threads(config.threads)

    checkpoint = None
    start_from = None
    if init is not None:
        if resume:
            raise InputError("--init starts a run from another checkpoint; --resume continues this run's own: pass one")
        start_from = load_checkpoint(init, robot=robot)
        model_config = ModelConfig.from_dict(start_from["config"])
    held = [name for name in (LAST, BEST, LOG_CSV, LOSS_PNG) if (run_dir / name).exists()]
    if not resume and not force and held:  # best.pt or a log without last.pt is still someone's run
        raise InputError(f"{run_dir / held[0]} exists; pass --resume to continue that run or --force to start afresh")
    if resume:
        checkpoint = load_checkpoint(run_dir / LAST, robot=robot)
        if checkpoint["dataset"]["sha256"] != digest:
            raise SettingsMismatchError(
                f"{run_dir / LAST} was trained on another dataset ({checkpoint['dataset']['path']}); resume with that file"
            )
        saved = TrainConfig(**checkpoint["training"])
        for key in ("batch_size", "lr", "val_fraction", "seed", "reverse", "subgoals", "noise", "schedule", "clearance",
                    "clearance_margin", "self_clearance"):
            if getattr(saved, key) != getattr(config, key):
                raise SettingsMismatchError(
                    f"{run_dir / LAST} was trained with {key} {getattr(saved, key)!r}, not {getattr(config, key)!r}; "
                    "resume with the run's settings (only --epochs and --device may change)"
                )
        model_config = ModelConfig.from_dict(checkpoint["config"])

    data = motion_set(dataset, model_config.step, reverse=config.reverse, subgoals=config.subgoals, seed=config.seed,
                      resampling=config.resampling)
    if start_from is not None and (data.human is not None) != (model_config.human_nodes > 0):
        raise InputError(f"--init {init} was trained {'with' if model_config.human_nodes else 'without'} the worker's arm, "
                         f"the dataset has {'arm poses' if data.human is not None else 'none'}: start from a model of the same kind")
    forward = data.full // 2 if config.reverse else data.full
    train_idx, val_idx = split_motions(forward, config.val_fraction, config.seed)
    if config.reverse:  # the held-out problems stay out in both directions; validation is forward only
        train_idx = np.concatenate([train_idx, train_idx + forward])
    if config.subgoals:  # prefixes of the training motions only; validation stays on full motions
        cut = np.arange(data.full, len(data))
        train_idx = np.concatenate([train_idx, cut[np.isin(data.parent[cut], train_idx)]])
    if checkpoint is None and start_from is None:
        stats = FeatureStats.from_corners(data.corners[data.box_mask])
        humans = 0 if data.human is None else int(data.human.shape[1])  # the worker's arm joints, if the data has them
        model_config = ModelConfig(
            **{**model_config.to_dict(), "obstacle_mean": stats.mean, "obstacle_std": stats.std, "robot": robot, "human_nodes": humans}
        )
    if model_config.robot != robot:
        raise FormatError(f"the model is for robot {model_config.robot!r}, the dataset for {robot!r}")

    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    model = KGNet(model_config).to(device)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.lr)
    history: list[EpochRecord] = []
    best = math.inf
    first_epoch = 1
    if checkpoint is not None:
        model.load_state_dict(checkpoint["state_dict"])
        optimizer.load_state_dict(checkpoint["optimizer"])
        history = [EpochRecord(**row) for row in checkpoint["history"]]
        best = float(checkpoint["best_val_loss"])
        first_epoch = int(checkpoint["epoch"]) + 1
        torch.set_rng_state(checkpoint["rng"]["torch"])
        _restore_numpy(rng, checkpoint["rng"]["numpy"])
        log.info("resuming %s at epoch %d", run_dir, first_epoch)
    elif start_from is not None:
        model.load_state_dict(start_from["state_dict"])  # a checkpoint of another shape fails here, not mid-epoch
        log.info("starting %s from %s", run_dir, init)
    # a resumed run keeps the record of what its first epoch started from
    origin = checkpoint.get("init") if checkpoint is not None else (
        {"path": str(init), "sha256": sha256_file(init)} if init is not None else None)

    tensors = _Tensors(data, model, device)
    n_batches = math.ceil(len(train_idx) / config.batch_size)
    busy = 0.0
    trained_motions = 0
    for epoch in range(first_epoch, config.epochs + 1):
        tick = time.perf_counter()
        lr = config.lr_at(epoch)
        for group in optimizer.param_groups:
            group["lr"] = lr
        model.train()
        order = train_idx[rng.permutation(len(train_idx))]
        total, seen = 0.0, 0
        phase = f"epoch {epoch}/{config.epochs}"
        for b in range(n_batches):
            motions = order[b * config.batch_size : (b + 1) * config.batch_size]
            loss = tensors.squared_error(motions, noise=config.noise, clearance=config.clearance,
                                         margin=config.clearance_margin,
                                         self_clearance=config.self_clearance).sum() / len(motions)
            if not torch.isfinite(loss):  # stop before a NaN step ruins the weights and reaches a checkpoint
                raise InputError(f"{phase}, batch {b + 1}: the training loss is not finite; the data or --lr is at fault "
                                 f"(last.pt keeps the last finite epoch, if any)")
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            total += float(loss.detach()) * len(motions)
            seen += len(motions)
            if progress is not None:
                progress(phase, b + 1, n_batches, total / seen)
        train_loss = total / max(seen, 1)
        val_loss, val_step, val_clear = evaluate(tensors, data, val_idx, margin=config.clearance_margin)
        objective = val_loss + config.clearance * val_clear if config.clearance > 0 else val_loss
        if not math.isfinite(objective):
            raise InputError(f"{phase}: the validation loss is not finite; the data or --lr is at fault "
                             f"(last.pt keeps the last finite epoch, if any)")
        seconds = time.perf_counter() - tick
        busy += seconds
        trained_motions += seen
        record = EpochRecord(epoch, train_loss, val_loss, val_step, seen, int(len(data.samples(train_idx))), seconds, lr,
                             val_clear, objective)
        history.append(record)
        improved = objective < best
        best = min(best, objective)
        fields = dict(
            optimizer=optimizer.state_dict(),
            epoch=epoch,
            train_loss=train_loss,
            val_loss=val_loss,
            best_val_loss=best,
            history=[asdict(r) for r in history],
            dataset={"path": str(data_path), "sha256": digest},
            training=config.to_dict(),
            rng={"torch": torch.get_rng_state(), "numpy": _numpy_state(rng)},
            command=command,
            init=origin,
        )
        save_checkpoint(run_dir / LAST, model, **fields)
        if improved:
            save_checkpoint(run_dir / BEST, model, **fields)
        write_log(run_dir, history)
        log.info("%s train %.5g val %.5g (%.1f s)", phase, train_loss, val_loss, seconds)
    return TrainResult(run_dir, tuple(history), best, trained_motions / busy if busy > 0 else 0.0)


def evaluate(tensors: _Tensors, data: MotionSet, motions: np.ndarray, chunk: int = 256,
             margin: float = 0.02) -> tuple[float, float, float]:
    """(paper loss averaged over ``motions``, mean per-step error norm [rad],
    clearance penalty [m^2] with ``margin`` summed over a motion's predictions, averaged over ``motions``)."""
    if len(motions) == 0:
        return math.nan, math.nan, math.nan
    was_training = tensors.model.training
    tensors.model.eval()
    total, norm_sum, count, clear = 0.0, 0.0, 0, 0.0
    with torch.no_grad():
        for i in range(0, len(motions), chunk):
            pred, idx = tensors.forward(motions[i : i + chunk])
            err = ((pred - tensors.target[idx]) ** 2).sum(dim=1)
            total += float(err.sum())
            norm_sum += float(err.sqrt().sum())
            count += len(err)
            if tensors.boxes is not None:
                clear += float(tensors.penalty(pred, idx, margin).sum())
    tensors.model.train(was_training)
    return total / len(motions), norm_sum / max(count, 1), clear / len(motions)
