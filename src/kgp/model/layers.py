"""The network's pieces: the graph convolution (the paper's Eq. (2)), its normalisation over kgp's
graph in closed form, and the straight step of the ``straight_prior`` archs."""

from __future__ import annotations

import math

import torch
from torch import nn

from kgp.learning.graph import JOINTS, structure

#: The joint chain with self-loops, (6, 6), and each joint's degree within it.
_CHAIN = structure(0)[:JOINTS, :JOINTS] + torch.eye(JOINTS, dtype=torch.float64)
_CHAIN_DEGREE = _CHAIN.sum(dim=1)


class GraphConvolution(nn.Module):
    r"""Layer-wise propagation rule of Kipf & Welling (2017), the paper's Eq. (2).

    .. math::
        H' = \mathrm{ReLU}\big(\hat A \, H W + b\big), \qquad
        \hat A = \tilde D^{-1/2} (A + I) \tilde D^{-1/2}

    The bias ``b`` is PyTorch Geometric's ``GCNConv`` default; the paper's equation
    omits biases as is customary.

    Args:
        in_channels: input feature width F_in.
        out_channels: output width F_out.

    Shapes:
        - input: features (B, N, F_in), adjacency (B, N, N) with row = receiving node
        - output: (B, N, F_out)
    """

    def __init__(self, in_channels: int, out_channels: int) -> None:
        super().__init__()
        self.in_channels = in_channels
        self.out_channels = out_channels
        self.weight = nn.Parameter(torch.empty(out_channels, in_channels))
        self.bias = nn.Parameter(torch.empty(out_channels))
        self.reset_parameters()

    def reset_parameters(self) -> None:
        nn.init.kaiming_uniform_(self.weight, a=math.sqrt(5))
        bound = 1.0 / math.sqrt(self.in_channels)
        nn.init.uniform_(self.bias, -bound, bound)

    def forward(self, x: torch.Tensor, adjacency: torch.Tensor) -> torch.Tensor:
        return torch.relu(torch.bmm(adjacency, x @ self.weight.T) + self.bias)

    def extra_repr(self) -> str:
        return f"{self.in_channels}, {self.out_channels}"


def normalisation(degree: str, present: torch.Tensor, group: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, float]:
    """The rows of ``A_hat`` in closed form: (chain part (B, 6, 6), the weight of every
    non-joint node in a joint row (B, 6, 1), a non-joint node's self-loop weight).

    ``degree`` (:attr:`kgp.learning.archs.Arch.degree`): ``receivers``: joint degree 1 + chain neighbours +
    present non-joint nodes, non-joint degree 1. ``senders`` (the paper's D~): joint degree 1 + chain
    neighbours (a joint sends only along the chain), non-joint degree 1 + 6 (it sends to every joint).

    Shapes: present (G, M, 1) (1 for a present non-joint node), group (B,) long in [0, G).
    """
    if degree == "senders":
        degrees = _CHAIN_DEGREE.to(present).expand(len(group), JOINTS)
        other = 1.0 + JOINTS
    else:
        degrees = _CHAIN_DEGREE.to(present) + (JOINTS + present.sum(dim=1))[group]  # (B, 6)
        other = 1.0
    inv_sqrt = degrees.rsqrt()
    chain = _CHAIN.to(present) * (inv_sqrt.unsqueeze(-1) * inv_sqrt.unsqueeze(-2))
    return chain, inv_sqrt.unsqueeze(-1) / math.sqrt(other), 1.0 / other


def straight_step(current: torch.Tensor, goal: torch.Tensor, step: float) -> torch.Tensor:
    """The step from ``current`` toward ``goal`` of Euclidean length ``min(step, |goal - current|)``; (B, 6)."""
    delta = goal - current
    norm = delta.norm(dim=-1, keepdim=True)
    return delta * torch.clamp(step / norm.clamp_min(1e-12), max=1.0)
