"""A worker's checker cache: a checker is reused only for the same workspace and settings."""

from __future__ import annotations

import pytest

from conftest import SHIPPED
from kgp.oracle.human import with_arm
from kgp.parallel import checkers
from kgp.parallel.checkers import KEPT, close_checkers, open_checkers, worker_checker
from kgp.world.workspace import load_workspace


@pytest.fixture
def workspaces():
    close_checkers()
    yield [load_workspace(SHIPPED / "train" / f"ws{n:02d}.yaml") for n in range(1, KEPT + 3)]
    close_checkers()


def test_a_second_run_with_other_checker_settings_gets_its_own_checker(workspaces):
    """A second in-process oracle run at another resolution (or backend, or motion check) used to reuse
    the first run's checker: the cache was keyed by the workspace YAML only."""
    workspace = workspaces[0]
    first = worker_checker(workspace, 0.01, "fast")
    assert worker_checker(workspace, 0.01, "fast") is first  # same settings: reused
    coarse = worker_checker(workspace, 0.05, "fast")
    assert coarse is not first and coarse.resolution == 0.05
    certified = worker_checker(workspace, 0.01, "fast", "certified")
    assert certified.motion_check == "certified" and certified is not first
    bullet = worker_checker(workspace, 0.01, "pybullet")
    assert bullet.backend == "pybullet" and first.resolution == 0.01


def test_the_arm_is_part_of_the_key(workspaces):
    plain = worker_checker(workspaces[0], 0.01, "fast")
    armed = worker_checker(with_arm(workspaces[0]), 0.01, "fast")
    assert plain is not armed and armed.has_human and not plain.has_human


def test_an_equal_workspace_read_again_reuses_the_checker(workspaces):
    first = worker_checker(workspaces[0], 0.01)
    again = load_workspace(SHIPPED / "train" / "ws01.yaml")
    assert again is not workspaces[0] and worker_checker(again, 0.01) is first


def test_at_most_kept_checkers_stay_open_and_the_oldest_goes_first(workspaces):
    made = [worker_checker(w, 0.01) for w in workspaces]
    assert open_checkers() == KEPT
    kept = list(checkers._checkers.values())
    assert kept == made[-KEPT:]  # the first ones were closed to make room
    assert worker_checker(workspaces[-1], 0.01) is made[-1]
    close_checkers()
    assert open_checkers() == 0
