"""Where the neural planners get their network: a checkpoint path or the shipped model."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from kgp.errors import InputError
from kgp.robot import Robot

#: The shipped models by name (docs/results.md): ``kg-general`` (the default), ``kg-static`` fine-tuned on
#: generated scenes of the five scene families beside the disassembly data; ``kg-static``, trained on the 12
#: shipped training workspaces (the paper's tables); ``kg-dynamic``, trained with the worker's arm in ws01
#: (human nodes).
SHIPPED_MODELS = {"kg-general": "kg-general.pt", "kg-static": "kg-static.pt", "kg-dynamic": "kg-dynamic.pt"}
#: The default model's name and file.
DEFAULT_MODEL = "kg-general"
SHIPPED_MODEL = SHIPPED_MODELS[DEFAULT_MODEL]


def shipped_model_path(name: str = DEFAULT_MODEL) -> Path:
    return Path(str(resources.files("kgp") / "assets" / "models" / SHIPPED_MODELS[name]))


def resolve_model(path: Path | str | None, robot: Robot | str):
    """Load ``path`` (a checkpoint file, a shipped model's name, or None for the default, ``kg-general``)
    as a network with ``predict``, refused unless it was trained for ``robot`` (a
    :class:`~kgp.robot.Robot` or its name: the workspace's, the dataset's).

    Planning feeds the network batches of two graphs; one torch thread is
    fastest for that (more threads only add synchronisation), so it is set here.
    """
    import torch

    from kgp.model import load_model

    torch.set_num_threads(1)

    return load_model(model_file(path), robot)


def model_file(path: Path | str | None) -> Path:
    """The checkpoint file a ``--model`` value names: a file, a shipped model's name, or None (the default,
    ``kg-general``)."""
    if path is None:
        path = DEFAULT_MODEL
    if str(path) in SHIPPED_MODELS and not Path(path).exists():
        name = str(path)
        path = shipped_model_path(name)
        if not path.is_file():
            raise InputError(f"this kgp has no shipped model {name}; train one with `kgp train` and pass --model PATH")
    return Path(path)
