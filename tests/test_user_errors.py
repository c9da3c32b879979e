"""Conditions the user causes are InputError (one line, exit 2), never RuntimeError/ValueError ("internal error")."""

from __future__ import annotations

import numpy as np
import pytest

from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.model import ModelConfig
from kgp.oracle.problems import sample_pair


class NowhereFree(CollisionChecker):
    """The real checker plus a rule: every configuration with shoulder lift above -3 rad collides.

    Nearly all of the joint space is blocked, as in a workspace packed with boxes: a query
    or problem generator must give up with a line the user can act on.
    """

    def is_valid(self, q) -> bool:
        return float(q[1]) < -3.0 and super().is_valid(q)

    def is_valid_batch(self, qs):
        qs = np.asarray(qs, dtype=float)
        return (qs[:, 1] < -3.0) & super().is_valid_batch(qs)


@pytest.mark.parametrize("kwargs", [dict(arch="transformer"), dict(hidden=0), dict(step=float("nan")), dict(human_nodes=-1)])
def test_a_bad_model_config_is_an_input_error(kwargs):
    with pytest.raises(InputError):
        ModelConfig(**kwargs, robot="ur5e")


@pytest.mark.parametrize("resolution", [0.0, -0.01, float("inf"), float("nan")])
def test_a_bad_checker_resolution_is_an_input_error(make_workspace, resolution):
    with pytest.raises(InputError, match="resolution must be a positive number of radians"):
        CollisionChecker(make_workspace(), resolution=resolution)


def test_no_valid_problem_is_an_input_error(make_workspace, monkeypatch):
    import kgp.oracle.problems

    monkeypatch.setattr(kgp.oracle.problems, "MAX_TRIES", 200)  # the loop's bound, not its outcome
    with NowhereFree(make_workspace(name="packed")) as checker:
        rng = np.random.default_rng(3)
        with pytest.raises(InputError, match="packed: no valid start/goal pair in 200 tries"):
            sample_pair(checker, rng)
