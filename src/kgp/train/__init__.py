"""Training the motion generator on oracle motions (KG-Planner Sec. IV-C).

Each solved train-split oracle path is resampled so that consecutive states are at most
``step`` [rad] apart (:mod:`kgp.train.targets`); a motion ``theta_0 .. theta_T`` gives T
samples ``(theta_t, goal, workspace) -> theta_{t+1}`` (:mod:`kgp.train.motions`). The loss
is the paper's (:mod:`kgp.train.loss`):

    l = 1/N_p * sum_p sum_t || theta_{p,t+1} - theta_hat_{p,t+1} ||^2

with batches built from whole motions. A seeded share of the *train* split is held out for
validation; the test split is never read past its labels.

Every epoch writes ``last.pt`` (and ``best.pt`` on a validation improvement),
``train_log.csv`` and ``loss.png`` in the run folder, all atomically
(:mod:`kgp.train.checkpoint`, :mod:`kgp.train.runlog`). A resumed run restores the model,
optimizer and both random streams, so it ends bit for bit where an uninterrupted run would.
The loop itself is :mod:`kgp.train.loop`.
"""

from kgp.train.config import TrainConfig
from kgp.train.loop import TrainResult, train
from kgp.train.runlog import BEST, LAST, LOG_COLUMNS, LOG_CSV, LOSS_PNG, EpochRecord

__all__ = ["BEST", "LAST", "LOG_COLUMNS", "LOG_CSV", "LOSS_PNG", "EpochRecord", "TrainConfig", "TrainResult", "train"]
