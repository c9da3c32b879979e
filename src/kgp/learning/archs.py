"""The motion generator's named variants (torch-free, so the CLI can list them fast)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Arch:
    """A named network variant.

    Attributes:
        features: node-feature kind (a key of :data:`kgp.learning.graph.FEATURES`).
        residual: predict the step ``q_next - q`` in units of ``step`` instead of ``q_next``.
        description: one line for docs and ``--help``.
        joint_readout: read out the six current-joint embeddings (concatenated, in joint
            order) beside the paper's sum over all nodes.
        straight_prior: (with ``residual``) the network corrects the straight step toward
            the goal, ``q + (g - q) * min(1, step / |g - q|)``, instead of staying put.
        degree: the degree matrix D~ of the normalisation ``D~^-1/2 (A + I) D~^-1/2``:
            ``senders`` is the paper's Eq. 2 as written (its matrix has a row per sender,
            ``D~_mm = sum_i A~_mi``: 1 + the nodes m sends to), ``receivers`` the row sums
            of the receiving matrix (1 + the nodes m aggregates: Kipf & Welling's in-degree).
    """

    features: str
    residual: bool
    description: str
    joint_readout: bool = False
    straight_prior: bool = False
    degree: str = "receivers"

    def __post_init__(self) -> None:
        if self.degree not in ("senders", "receivers"):
            raise ValueError(f"degree must be senders or receivers, got {self.degree!r}")


#: The registry of architectures.
ARCHS: dict[str, Arch] = {
    # With the sum read-out over the (symmetric) chain, ``paper`` cannot tell q from q reversed:
    # f(q, g) = f(q[::-1], g[::-1]) exactly (tests/test_model.py, docs/model.md).
    "paper": Arch("paper", False, "the paper: raw zero-padded features, predicts q_next", degree="senders"),
    "paper-joint": Arch("paper", False, "the paper plus the 6 joint embeddings in the read-out (breaks the reversal symmetry)",
                        True, degree="senders"),
    "rich": Arch("rich", False, "sin/cos + normalised features, node identity, goal offset; predicts q_next"),
    "residual-sum": Arch("rich", True, "rich features; predicts the step (q_next - q) / step; sum read-out"),
    "residual": Arch("rich", True, "rich features; predicts the step; read-out: sum over nodes + the 6 joint embeddings", True),
    "residual-goal": Arch("rich", True, "as residual, correcting the straight step toward the goal", True, True),
    "residual-goal-near": Arch("rich-near", True, "as residual-goal, each joint and goal node told what its link has near it "
                               "(kgp.model.near)", True, True),
}
#: The default architecture (the winner of the validation ablation in docs/model.md).
DEFAULT_ARCH = "residual-goal"
