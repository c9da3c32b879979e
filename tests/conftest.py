"""Shared fixture factories: real workspaces, real checkers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kgp.collision import CollisionChecker
from kgp.scenes import TABLE
from kgp.workspace import Box, Workspace

REPO = Path(__file__).resolve().parents[1]
SHIPPED = REPO / "src" / "kgp" / "assets" / "workspaces"


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def make_workspace():
    """Factory: a workspace of the given boxes (plus the table unless ``table=False``)."""

    def factory(*boxes: Box, table: bool = True, name: str = "test") -> Workspace:
        return Workspace(name=name, obstacles=((TABLE,) if table else ()) + tuple(boxes))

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
