"""The oracle worker's checker cache: a checker is reused only for the same workspace and settings."""

from __future__ import annotations

import pytest

from kgp.oracle import run


@pytest.fixture
def fresh_cache():
    run._worker_checkers.clear()
    yield run._worker_checkers
    for checker in run._worker_checkers.values():
        checker.close()
    run._worker_checkers.clear()


def test_a_second_run_with_other_checker_settings_gets_its_own_checker(shipped, fresh_cache):
    """A second in-process run at another resolution (or backend, or motion check) used to reuse
    the first run's checker: the cache was keyed by the workspace YAML only."""
    workspace = shipped[0]
    first = run._checker(workspace, 0.01, "fast")
    assert run._checker(workspace, 0.01, "fast") is first  # same settings: reused
    coarse = run._checker(workspace, 0.05, "fast")
    assert coarse is not first and coarse.resolution == 0.05
    certified = run._checker(workspace, 0.01, "fast", "certified")
    assert certified.motion_check == "certified"
    bullet = run._checker(workspace, 0.01, "pybullet")
    assert bullet.backend == "pybullet" and first.resolution == 0.01


def test_the_arm_is_part_of_the_key(shipped, fresh_cache):
    from kgp.oracle.human import with_arm

    workspace = shipped[0]
    plain = run._checker(workspace, 0.01, "fast")
    armed = run._checker(with_arm(workspace), 0.01, "fast")
    assert plain is not armed and armed.has_human and not plain.has_human
