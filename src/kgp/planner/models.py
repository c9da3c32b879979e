"""Where the neural planners get their network: a checkpoint path or the shipped model."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from kgp.errors import InputError

#: The model trained on the shipped training workspaces (see docs/results.md).
SHIPPED_MODEL = "kg-static.pt"


def shipped_model_path() -> Path:
    return Path(str(resources.files("kgp") / "assets" / "models" / SHIPPED_MODEL))


def resolve_model(path: Path | None, robot: str = "ur5e"):
    """Load ``path`` (or the shipped model) as a network with ``predict``.

    Planning feeds the network batches of two graphs; one torch thread is
    fastest for that (more threads only add synchronisation), so it is set here.
    """
    import torch

    from kgp.model import load_model

    torch.set_num_threads(1)

    if path is None:
        path = shipped_model_path()
        if not path.is_file():
            raise InputError("this kgp has no shipped model yet; train one with `kgp train` and pass --model PATH")
    return load_model(path, robot)
