""":func:`adapt`: the oracle phase, the training phase and the adapted model, resumable through the work folder."""

from __future__ import annotations

import hashlib
import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from kgp import __version__
from kgp.adapt.oracle import Report, counts, query_mode, run_oracle_phase
from kgp.adapt.settings import AdaptSettings
from kgp.adapt.tune import run_train_phase
from kgp.adapt.work import ORACLE_FILE, TRAIN_DIR, AdaptState, open_state, work_folder
from kgp.collision import CollisionChecker
from kgp.errors import FileExistsKgpError, InputError
from kgp.files.atomic import atomic_path, output_lock
from kgp.model import load_checkpoint, sha256_file
from kgp.planner.models import model_file
from kgp.train import BEST, LAST
from kgp.world.workspace import Workspace, load_workspace

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class AdaptResult:
    """What an adaptation produced.

    Attributes:
        out: the adapted model (a ``kgp-model/1`` checkpoint with an ``adapted`` record).
        work: its work folder (:func:`kgp.adapt.work.work_folder`).
        problems: oracle problems of the cell; solved: those solved; train_solved: those the training learned from.
        epochs: training epochs run; best_epoch: the written model's (the best validation objective, best_val_loss).
        oracle_s, train_s: seconds the two phases ran, over every run of this adaptation.
        already_done: the work folder said the adaptation had finished: nothing ran.
    """

    out: Path
    work: Path
    problems: int
    solved: int
    train_solved: int
    epochs: int
    best_epoch: int
    best_val_loss: float
    oracle_s: float
    train_s: float
    already_done: bool = False


def adapt(
    cell_path: str | os.PathLike,
    out: str | os.PathLike,
    settings: AdaptSettings = AdaptSettings(),
    model: str | os.PathLike | None = None,
    force: bool = False,
    progress: Report | None = None,
    command: str = "",
) -> AdaptResult:
    """Specialise ``model`` (default: the shipped default model) to the cell in ``cell_path``; write ``out``.

    Plans oracle problems in the cell (uniform, non-trivial, reachable pairs: :mod:`kgp.oracle`) for the
    oracle's share of the budget, fine-tunes the model on them for the rest, and writes the best epoch's
    checkpoint to ``out``. Everything in between lives in ``<out>.adapt/``; calling again with the same
    cell, model and seed continues an interrupted adaptation (a finished one is not redone).

    Raises:
        InputError: a bad cell, model or output; ``out`` exists and is no finished adaptation of this
            one (without ``force``); the oracle solved no training problem in its budget.
        SettingsMismatchError: the work folder holds an adaptation of another cell, model or seed.
    """
    cell_path, out = Path(cell_path), Path(out)
    cell = load_workspace(cell_path)
    CollisionChecker(cell).close()  # refuses a cell cutting into the base before any work
    base_path = model_file(model)
    base = load_checkpoint(base_path, robot=cell.robot)
    if int(base.get("config", {}).get("human_nodes", 0) or 0):
        raise InputError(f"--model {base_path} was trained with the worker's arm; kgp adapt adapts static models only")
    if out.is_dir():
        raise InputError(f"--out {out} is a folder; give the model file to write, e.g. {out / 'adapted.pt'}")
    work = work_folder(out)
    identity = _identity(cell, base_path, settings.seed, query_mode(cell, settings))
    with output_lock(work, folder=True):
        state = open_state(work, identity, force)
        if state.phase == "done" and out.exists():
            return _result(out, work, state, already_done=True)
        if out.exists() and not force and state.phase != "done":
            raise FileExistsKgpError(out)
        _run_phases(cell, base_path, base, state, settings, work, progress, command)
        _write_model(out, work, state, cell, cell_path, base_path, settings, command)
        state.phase = "done"
        state.save(work)
        return _result(out, work, state)


def _run_phases(cell: Workspace, base_path: Path, base: dict[str, Any], state: AdaptState, settings: AdaptSettings,
                work: Path, progress: Report | None, command: str) -> None:
    """The phases ``state`` has not finished: the oracle, then the training."""
    data = work / ORACLE_FILE
    if state.phase == "oracle":
        run_oracle_phase(cell, data, state, settings, work, progress)
        state.problems, state.solved, train_solved = counts(data)
        if not train_solved:
            raise InputError(f"the oracle solved no training problem of {cell.name} in {state.oracle_s:.0f} s "
                             f"({state.problems} planned); give kgp adapt more --minutes or --problems")
        state.phase = "train"
        state.save(work)
    if state.phase == "train":
        result = run_train_phase(data, work / TRAIN_DIR, base_path, base, state, settings, work, progress, command)
        if result is not None:
            log.info("adapt: %d epochs, best validation objective %.4g", len(result.history), result.best_val_loss)


def _identity(cell: Workspace, base_path: Path, seed: int, queries: str) -> dict[str, Any]:
    """What a resumed adaptation must match: the cell's YAML, the base model's bytes, the seed, the query mode."""
    text = cell.to_yaml()
    return {
        "cell": {"name": cell.name, "sha256": hashlib.sha256(text.encode()).hexdigest()},
        "model": {"path": str(base_path), "sha256": sha256_file(base_path)},
        "seed": int(seed),
        "queries": queries,
    }


def _write_model(out: Path, work: Path, state: AdaptState, cell: Workspace, cell_path: Path, base_path: Path,
                 settings: AdaptSettings, command: str) -> None:
    """``out``: the training's best checkpoint (else its last) with the ``adapted`` record added."""
    run_dir = work / TRAIN_DIR
    source = run_dir / BEST if (run_dir / BEST).exists() else run_dir / LAST
    checkpoint = load_checkpoint(source, robot=None)
    trained = int(load_checkpoint(run_dir / LAST, robot=None).get("epoch", 0))
    checkpoint["adapted"] = {
        "from": state.identity["model"],
        "cell": {**state.identity["cell"], "path": str(cell_path), "yaml": cell.to_yaml()},
        "seed": state.identity["seed"],
        "queries": state.identity["queries"],
        "problems": state.problems,
        "solved": state.solved,
        "epochs": trained,
        "minutes": float(settings.minutes),
        "oracle_s": float(state.oracle_s),
        "train_s": float(state.train_s),
        "work": str(work),
        "command": command,
        "kgp_version": __version__,
    }
    with atomic_path(out) as tmp:
        torch.save(checkpoint, tmp)
    log.info("adapt: wrote %s from %s", out, source)


def _result(out: Path, work: Path, state: AdaptState, already_done: bool = False) -> AdaptResult:
    record = load_checkpoint(out, robot=None)
    _, _, train_solved = counts(work / ORACLE_FILE)
    adapted = record.get("adapted") or {}
    return AdaptResult(out, work, state.problems, state.solved, train_solved, int(adapted.get("epochs", 0)),
                       int(record.get("epoch", 0)), float(record.get("best_val_loss", math.nan)), state.oracle_s,
                       state.train_s, already_done)
