"""One DAgger round (Ross, Gordon & Bagnell 2011) for the neural planners: roll out, label, aggregate.

Imitation learning trains the network only on states the oracle visits; the planner then
drifts into states the oracle never showed it (a repair sliding along a box surface), where
its predictions are worst. A round fixes that from files to files:

1. **Roll out** the neural planner (``kg-b`` by default) on ``problems`` seeded *train-split*
   problems of the oracle's own (the test split and earlier rounds' labels are never rolled
   out), recording every planning step through the planner's ``observer``: the frontier
   state it predicted from, the target it aimed at, whether the prediction was feasible as
   predicted and whether it was accepted (:mod:`kgp.dagger.rollout`).
2. **Choose** up to ``states`` visited states per rollout: first those whose prediction could
   not be repaired (where the rollout failed), then, seeded, among those that needed repair.
   A rollout that solved without repair gives none: the network already does right there.
3. **Label** each chosen state with an oracle continuation from it to the target its branch
   aimed at (the goal for the forward branch, the start for the backward one):
   :func:`kgp.contract.ompl.plan_ompl` with RRTConnect + simplification or RRT*. Only an
   exact, re-validated path is ``solved``; the others are kept with their status (training
   reads solved ones only) (:mod:`kgp.dagger.worker`).
4. **Aggregate**: write the input dataset's problems plus one new train-split problem per
   label, in the same ``kgp-oracle/1`` file format, with ``/problems/round`` (0 for the
   oracle's own problems, ``r`` for round ``r``'s) and the root attribute ``rounds`` (JSON:
   every round's settings, the input dataset's and the model's sha256, and what it found)
   (:mod:`kgp.dagger.rounds`, :mod:`kgp.dagger.round`).

Rollouts end by the planner's step and repair budgets, not by the clock (``rollout_time_s``
is generous), so they are deterministic: a resumed round rolls every problem out again,
finds the same states, and labels only those neither the output file nor its journal hold.
Like ``kgp oracle``, finished labels go to ``<out>.journal`` (flushed) and the output is
rewritten atomically every :data:`CHECKPOINT_S` seconds, under an exclusive output lock.
"""

from kgp.dagger.rollout import Rollout, Visit, choose_states, roll_out
from kgp.dagger.round import CHECKPOINT_S, RoundSummary, aggregate
from kgp.dagger.rounds import read_rounds, write_augmented
from kgp.dagger.settings import RoundSettings

__all__ = ["CHECKPOINT_S", "Rollout", "RoundSettings", "RoundSummary", "Visit", "aggregate", "choose_states", "read_rounds",
           "roll_out", "write_augmented"]
