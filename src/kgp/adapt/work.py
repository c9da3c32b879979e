"""The work folder of an adaptation, ``<out>.adapt/``, and the state that makes it resumable.

It holds ``oracle.h5`` (the cell's oracle dataset, with its journal while the oracle runs),
``train/`` (the fine-tuning run: ``last.pt``, ``best.pt``, ``train_log.csv``) and
``adapt.json`` (:class:`AdaptState`: what is being adapted, the phase reached and the seconds
spent so far). Rerunning the same command reads it back and continues where the last run stopped.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from kgp.errors import FormatError, SettingsMismatchError
from kgp.files.atomic import atomic_write_text
from kgp.files.formats import ADAPT_FORMAT

ORACLE_FILE = "oracle.h5"
TRAIN_DIR = "train"
STATE_FILE = "adapt.json"
#: The phases, in order: the oracle plans, the training runs, the model is written.
PHASES = ("oracle", "train", "done")


def work_folder(out: str | Path) -> Path:
    """The work folder of the model ``out``: ``<out>.adapt`` beside it."""
    out = Path(out)
    return out.with_name(out.name + ".adapt")


@dataclass
class AdaptState:
    """What ``adapt.json`` holds; written after every oracle chunk, every epoch and every phase.

    Attributes:
        identity: what a resumed run must match: the cell (``name``, ``sha256`` of its YAML),
            the base model (``path``, ``sha256``), the seed and the oracle's query mode.
        phase: the phase reached (:data:`PHASES`).
        oracle_s: seconds the oracle ran, over every run of this adaptation.
        train_s: seconds the training ran, likewise.
        problems: problems in the oracle file once the oracle ended; solved: those solved.
    """

    identity: dict[str, Any]
    phase: str = "oracle"
    oracle_s: float = 0.0
    train_s: float = 0.0
    problems: int = 0
    solved: int = 0

    def save(self, work: Path) -> None:
        atomic_write_text(work / STATE_FILE, json.dumps({"format": ADAPT_FORMAT, **asdict(self)}, indent=2) + "\n")


def read_state(work: Path) -> AdaptState | None:
    """The state in ``work``, or None if it has none."""
    path = work / STATE_FILE
    if not path.exists():
        return None
    try:
        raw = json.loads(path.read_text(encoding="utf-8"))
        if raw.pop("format") != ADAPT_FORMAT:
            raise ValueError("format")
        state = AdaptState(**raw)
        if state.phase not in PHASES or not isinstance(state.identity, dict):
            raise ValueError("phase")
        state.oracle_s, state.train_s = float(state.oracle_s), float(state.train_s)
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        raise FormatError(f"{path}: not a readable {ADAPT_FORMAT} state file; pass --force to start the adaptation afresh") from None
    return state


def open_state(work: Path, identity: dict[str, Any], force: bool) -> AdaptState:
    """The state to continue in ``work``, or a fresh one (``force`` first removes what ``work`` holds).

    Raises:
        SettingsMismatchError: ``work`` holds an adaptation of another cell, model or seed.
    """
    if force:
        clear(work)
    state = read_state(work)
    if state is None:
        return AdaptState(identity)
    if state.identity != identity:
        was = state.identity
        raise SettingsMismatchError(
            f"{work} holds an adaptation of cell {was.get('cell', {}).get('name')!r} from {was.get('model', {}).get('path')} "
            f"(seed {was.get('seed')}, queries {was.get('queries')}), not this one; rerun with those, pass --force to start "
            "afresh, or choose another --out"
        )
    return state


def clear(work: Path) -> None:
    """Remove what an adaptation wrote in ``work`` (only its own files; the folder and its lock stay)."""
    for name in (STATE_FILE, ORACLE_FILE, ORACLE_FILE + ".journal"):
        (work / name).unlink(missing_ok=True)
    if (work / TRAIN_DIR).is_dir():
        shutil.rmtree(work / TRAIN_DIR)
