"""Problems are seeded per (seed, workspace, index): valid, non-trivial, split 90/10 exactly."""

from __future__ import annotations

import numpy as np
import pytest

from kgp.oracle.problems import SPLIT_BLOCK, TEST, make_problem, problem_seed, sample_pair, split_of


def test_problems_are_valid_nontrivial_and_reproducible(shipped, make_checker):
    checker = make_checker(shipped[0])
    for index in range(8):
        problem = make_problem(checker, 7, 0, index)
        assert checker.is_valid(problem.start) and checker.is_valid(problem.goal)
        assert not checker.is_motion_valid(problem.start, problem.goal)
        again = make_problem(checker, 7, 0, index)
        assert np.array_equal(problem.start, again.start) and np.array_equal(problem.goal, again.goal)
        assert problem.seed == again.seed == problem_seed(7, 0, index)
        # the stored per-problem seed alone regenerates the pair
        start, goal = sample_pair(checker, np.random.default_rng(problem.seed))
        assert np.array_equal(start, problem.start) and np.array_equal(goal, problem.goal)


def test_allow_trivial_keeps_straight_motions(make_workspace, make_checker):
    checker = make_checker(make_workspace(table=False, name="empty"))
    problem = make_problem(checker, 0, 0, 0, allow_trivial=True)
    assert checker.is_motion_valid(problem.start, problem.goal)


@pytest.mark.parametrize("seed", [0, 1, 99])
def test_split_is_exactly_one_in_ten_and_stable_under_extension(seed):
    for workspace_index in range(3):
        splits = [split_of(seed, workspace_index, i) for i in range(800)]
        assert splits.count(TEST) == 80
        blocks = np.array(splits).reshape(-1, SPLIT_BLOCK)
        assert np.all((blocks == TEST).sum(axis=1) == 1)


def test_seeds_differ_between_workspaces_and_problems():
    seeds = {problem_seed(0, w, i) for w in range(5) for i in range(200)}
    assert len(seeds) == 1000
    assert all(0 <= s < 2**63 for s in seeds)
