"""kg-hybrid keeps time for its RRTConnect repair however slow the network's steps are."""

from __future__ import annotations

import time

import numpy as np
import pytest

from conftest import SHIPPED
from kgp.collision import CollisionChecker
from kgp.errors import InputError
from kgp.planner.kg import KGOptions
from kgp.planner.queries import random_query
from kgp.planner.registry import make_planner
from kgp.sampling.reachability import Roadmap, RoadmapConfig
from kgp.scenes import make_workspace
from kgp.world.workspace import load_workspace
from standin import StepToward


class SlowStepToward(StepToward):
    """StepToward on a machine where every forward pass takes ``delay`` seconds."""

    def __init__(self, step: float, delay: float) -> None:
        super().__init__(step)
        self.delay = delay

    def predict(self, current, goal, corners):
        time.sleep(self.delay)
        return super().predict(current, goal, corners)


@pytest.fixture(scope="module")
def queries():
    checker = CollisionChecker(load_workspace(SHIPPED / "train" / "ws04.yaml"))
    roadmap = Roadmap(checker, RoadmapConfig(nodes=500, seed=4))
    rng = np.random.default_rng(41)
    yield checker, [random_query(checker, rng, roadmap=roadmap) for _ in range(4)]
    checker.close()


def test_slow_neural_steps_leave_the_repair_its_share(queries):
    checker, pairs = queries
    limit, share = 1.0, 0.5
    for start, goal in pairs:
        model = SlowStepToward(0.3, delay=0.05)  # 20 steps fill the neural share; 50 would run past the limit
        planner = make_planner("kg-hybrid", model=model, neural_share=share)
        seen: list[float] = []
        planner.observer = lambda *args, seen=seen: seen.append(time.perf_counter())
        t0 = time.perf_counter()
        result = planner.plan(checker, start, goal, time_limit=limit)
        assert result.success, result.reason
        # the neural phases start no step past the share: the last step began before it (the longest
        # step, however slow the loaded machine made it, bounds how far past the share it ended)
        longest = max(np.diff([t0] + seen)) if seen else 0.0
        assert not seen or seen[-1] - t0 <= share * limit + longest + 0.02


@pytest.mark.parametrize("share", [0.0, -0.5, 1.5, float("nan")])
def test_the_share_is_validated(share):
    with pytest.raises(InputError, match="neural_share"):
        KGOptions(neural_share=share)



@pytest.fixture(scope="module")
def cage_queries():
    checker = CollisionChecker(make_workspace("cage", 1000))
    roadmap = Roadmap(checker, RoadmapConfig(nodes=500, seed=4))
    rng = np.random.default_rng(3)
    yield checker, [random_query(checker, rng, roadmap=roadmap) for _ in range(6)]
    checker.close()


def test_a_gap_that_runs_out_of_time_is_a_timeout(cage_queries):
    """OMPL's RRTConnect ends with an approximate path when its time runs out (here 0.1 ms: about half the
    gaps); kg-hybrid reported that as ``failed`` ("repair failed: the path stops short of the goal"), not as
    the query's time limit."""
    checker, pairs = cage_queries
    planner = make_planner("kg-hybrid", model=StepToward(0.3), gap="ompl")
    failures = [planner._gap(checker, start, goal, 1e-4, seed=0)[1] for start, goal in pairs]
    assert set(failures) <= {"", "timeout"}, failures  # "" where a gap was closed after all
    assert "timeout" in failures
