"""Shared fixture factories: real workspaces, real checkers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kgp.collision import CollisionChecker
from kgp.scenes import TABLE
from kgp.world.workspace import Box, Workspace

REPO = Path(__file__).resolve().parents[1]
SHIPPED = REPO / "src" / "kgp" / "assets" / "workspaces"


def urdf_generator():
    """tools/make_ur5e_urdf.py as a module (the URDFs' generator, not part of the package)."""
    import sys

    sys.path.insert(0, str(REPO / "tools"))
    try:
        import make_ur5e_urdf
    finally:
        sys.path.pop(0)
    return make_ur5e_urdf


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def make_workspace():
    """Factory: a workspace of the given boxes (plus the table unless ``table=False``)."""

    def factory(*boxes: Box, table: bool = True, name: str = "test") -> Workspace:
        return Workspace(name=name, obstacles=((TABLE,) if table else ()) + tuple(boxes), robot="ur5e")

    return factory


@pytest.fixture
def make_checker():
    """Factory: a CollisionChecker that is closed after the test."""
    made: list[CollisionChecker] = []

    def factory(workspace: Workspace, **kwargs) -> CollisionChecker:
        checker = CollisionChecker(workspace, **kwargs)
        made.append(checker)
        return checker

    yield factory
    for checker in made:
        checker.close()


# OMPL's nanobind bindings print ~45 "leaked ..." lines at interpreter exit,
# after pytest's summary; the CLI ends with os._exit for the same reason
# (kgp.cli.main). End the test process the same way, as the very last step,
# with pytest's own exit status.
_EXIT_STATUS: list[int] = []


def pytest_sessionfinish(session, exitstatus) -> None:
    _EXIT_STATUS.append(int(exitstatus))


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config) -> None:
    import os
    import sys

    if not _EXIT_STATUS or os.environ.get("KGP_PYTEST_NORMAL_EXIT"):
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_EXIT_STATUS[-1])
