"""``kgp-model/1`` checkpoints: a torch.save dict, read with ``weights_only=True`` (docs/formats.md).

The keys are :data:`kgp.files.formats.CHECKPOINT_KEYS`; :func:`save_checkpoint` writes the network's
part, the trainer (:mod:`kgp.train.checkpoint`) adds the rest.
"""

from __future__ import annotations

import hashlib
import os
import warnings
from pathlib import Path
from typing import Any

import torch

from kgp.errors import FormatError, InputError
from kgp.files.atomic import atomic_path
from kgp.files.formats import CHECKPOINT_REQUIRED, MODEL_FORMAT
from kgp.files.reading import require_regular
from kgp.model.config import ModelConfig
from kgp.model.net import KGNet
from kgp.robot import Robot


def sha256_file(path: str | os.PathLike) -> str:
    """The SHA-256 of a file's bytes, hex (read in 1 MiB chunks)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def save_checkpoint(path: str | os.PathLike, model: KGNet, **fields: Any) -> None:
    """Write a ``kgp-model/1`` checkpoint atomically (write, then rename).

    ``fields`` adds the other keys of :data:`kgp.files.formats.CHECKPOINT_KEYS`
    (optimizer, epoch, losses, dataset, training, rng); they must be tensors,
    dicts, lists, str, int, float, bool or None so ``weights_only`` loading works.
    """
    from kgp import __version__

    state = {k: v.detach().cpu().clone() for k, v in model.state_dict().items()}
    payload = {
        "format": MODEL_FORMAT,
        "kgp_version": __version__,
        "robot": model.config.robot,
        "config": model.config.to_dict(),
        "state_dict": state,
        **fields,
    }
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)


def load_checkpoint(path: str | os.PathLike, robot: Robot | str | None) -> dict[str, Any]:
    """Read a checkpoint dict with ``torch.load(weights_only=True)``.

    ``robot``: the robot the network must be trained for (a :class:`~kgp.robot.Robot` or its
    :attr:`~kgp.robot.Robot.name`), or None, said explicitly, to read a checkpoint of any robot.

    Raises:
        FormatError: the file is missing, not a kgp checkpoint, truncated, or for
            another robot than ``robot``.
    """
    robot = robot.name if isinstance(robot, Robot) else robot
    path = Path(path)
    require_regular(path, "checkpoint", FormatError)
    try:
        with warnings.catch_warnings():  # torch warns about a pickle protocol before refusing it; the line below says it
            warnings.simplefilter("ignore")
            data = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - torch raises many kinds for a bad file
        detail = str(exc).splitlines()[0][:160] if str(exc) else ""
        reason = f"{exc.__class__.__name__}: {detail}" if detail else exc.__class__.__name__
        raise FormatError(
            f"{path}: not a readable kgp checkpoint ({MODEL_FORMAT}); the file is truncated, corrupt "
            f"or of another kind ({reason})"
        ) from None
    if not isinstance(data, dict) or data.get("format") != MODEL_FORMAT:
        found = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise FormatError(f"{path}: not a kgp checkpoint: format is {found!r}, expected {MODEL_FORMAT!r}")
    missing = [k for k in CHECKPOINT_REQUIRED if k not in data]
    if missing:
        raise FormatError(f"{path}: kgp checkpoint lacks key(s) {', '.join(missing)}")
    if not isinstance(data["config"], dict) or not isinstance(data["state_dict"], dict) or not isinstance(data["robot"], str):
        raise FormatError(f"{path}: kgp checkpoint's config and state_dict must be mappings and robot a name; the file is damaged")
    if robot is not None and data["robot"] != robot:
        raise FormatError(f"{path}: checkpoint was trained for robot {data['robot'][:40]!r}; this needs {robot!r}")
    return data


#: Largest network a checkpoint may describe (the shipped one is 64 wide, 3 deep).
MAX_HIDDEN, MAX_LAYERS = 4096, 64


def model_from_checkpoint(data: dict[str, Any], source: str = "<checkpoint>") -> KGNet:
    """Rebuild the network from a loaded checkpoint dict."""
    try:
        config = ModelConfig.from_dict({"robot": data["robot"], **data["config"]})  # the file's robot, wherever the config leaves it out
        if not (config.hidden <= MAX_HIDDEN and config.layers <= MAX_LAYERS):  # a damaged size must not allocate gigabytes
            raise ValueError(f"hidden {config.hidden!r} and layers {config.layers!r} must be at most {MAX_HIDDEN} and {MAX_LAYERS}")
        model = KGNet(config)
        model.load_state_dict(data["state_dict"])
    except (TypeError, ValueError, KeyError, RuntimeError, AttributeError, OverflowError, InputError) as exc:
        raise FormatError(f"{source}: checkpoint config or weights do not fit a KGNet: {str(exc).splitlines()[0][:200]}") from None
    if not all(bool(torch.isfinite(t).all()) for t in model.state_dict().values() if t.is_floating_point()):
        raise FormatError(f"{source}: checkpoint weights hold NaN or infinity; the file is damaged")
    return model.eval()


def load_model(path: str | os.PathLike, robot: Robot | str | None) -> KGNet:
    """The trained :class:`KGNet` in ``path``, in eval mode on the CPU; trained for ``robot``
    (:func:`load_checkpoint`)."""
    return model_from_checkpoint(load_checkpoint(path, robot), str(path))
