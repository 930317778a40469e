"""SAC's networks: the squashed-Gaussian acting policy and a fused ensemble of Q networks.

The policy is a plain `PolicyNet` of kind "squashed_gaussian", so actors rebuild it from its
`PolicySpec`. The critics are one module with a leading ensemble dimension: every layer is one
batched matmul for all members, so the twin Q networks cost one matmul per layer, not two. Wide
layers add their bias after `torch.bmm` (a quarter less CPU time on one thread than `torch.baddbmm`,
whose beta=1 path is slow there); narrow ones use `baddbmm`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

from pogrl.learner.sac.config import SACConfig
from pogrl.policy.history import HistoryLayout
from pogrl.policy.networks import PolicyNet
from pogrl.proto import PolicySpec


def policy_spec(layout: HistoryLayout, config: SACConfig) -> PolicySpec:
    if layout.discrete:
        raise ValueError(
            f"SAC supports continuous (Box) action spaces only; this layout has {layout.action_dim} discrete "
            "actions (use PPO for discrete tasks)"
        )
    return PolicySpec(
        kind="squashed_gaussian",
        input_dim=layout.input_dim,
        action_dim=layout.action_dim,
        hidden=list(config.hidden),
        activation=config.activation,
    )


def squashed_policy(spec: PolicySpec, low: np.ndarray | None = None, high: np.ndarray | None = None) -> PolicyNet:
    """The acting network; `low`/`high` (the action bounds, default -1/1) set its affine squash."""
    policy = PolicyNet(spec)
    low_t = torch.full((spec.action_dim,), -1.0) if low is None else torch.as_tensor(low, dtype=torch.float32)
    high_t = torch.full((spec.action_dim,), 1.0) if high is None else torch.as_tensor(high, dtype=torch.float32)
    low_t, high_t = low_t.reshape(-1), high_t.reshape(-1)
    if low_t.shape != (spec.action_dim,) or high_t.shape != (spec.action_dim,):
        raise ValueError(f"action bounds must have {spec.action_dim} entries")
    if not (torch.isfinite(low_t).all() and torch.isfinite(high_t).all() and (high_t > low_t).all()):
        raise ValueError(f"SAC needs finite action bounds with high > low, got {low_t.tolist()}, {high_t.tolist()}")
    with torch.no_grad():
        policy.action_scale.copy_((high_t - low_t) / 2)
        policy.action_bias.copy_((high_t + low_t) / 2)
    return policy


class QEnsemble(nn.Module):
    """`members` independent MLP Q networks over [history, action], evaluated together.

    Parameters `weight{i}` [members, in, out] and `bias{i}` [members, 1, out] per layer, each
    member initialised like `nn.Linear` (uniform in +-1/sqrt(fan_in)), as SB3's critics are.
    """

    def __init__(self, input_dim: int, action_dim: int, hidden: Sequence[int], activation: str, members: int = 2):
        super().__init__()
        if activation not in ("relu", "tanh"):
            raise ValueError(f"unknown activation {activation!r}")
        self.input_dim = input_dim
        self.members = members
        # in place on each layer's fresh matmul output (its backward does not read that output): no extra tensor
        self.activation = torch.relu_ if activation == "relu" else torch.tanh_
        widths = [input_dim + action_dim, *hidden, 1]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in itertools.pairwise(widths):
            bound = 1.0 / math.sqrt(fan_in)
            self.weights.append(nn.Parameter(torch.empty(members, fan_in, fan_out).uniform_(-bound, bound)))
            self.biases.append(nn.Parameter(torch.empty(members, 1, fan_out).uniform_(-bound, bound)))

    def params(self) -> list[torch.Tensor]:
        """The tensors `forward` takes as `params`: weight0, bias0, weight1, bias1, ..."""
        return [t for pair in zip(self.weights, self.biases, strict=True) for t in pair]

    def forward(
        self, inputs: torch.Tensor, actions: torch.Tensor, params: Sequence[torch.Tensor] | None = None
    ) -> torch.Tensor:
        """Q values [members, n] of [n, input_dim] histories and [n, action_dim] actions.

        `params` (from `params()`, e.g. detached copies for the actor loss) replace the module's own.
        """
        tensors = self.params() if params is None else params
        return self.head(self.features(inputs, tensors), actions, tensors)

    def features(self, inputs: torch.Tensor, params: Sequence[torch.Tensor] | None = None) -> torch.Tensor:
        """The histories' share of the first layer's pre-activation, bias included: [members, n, hidden[0]].

        Q of several action batches at the same histories (the batch's and the policy's) reads one
        `features`; `head` adds each batch's share.
        """
        weight, bias = (self.params() if params is None else params)[:2]
        return torch.bmm(inputs.expand(self.members, -1, -1), weight[:, : self.input_dim]).add_(bias)

    def head(self, features: torch.Tensor, actions: torch.Tensor, params: Sequence[torch.Tensor]) -> torch.Tensor:
        """Q values [members, n] from the histories' `features` and [n, action_dim] actions."""
        x = torch.baddbmm(features, actions.expand(self.members, -1, -1), params[0][:, self.input_dim :])
        last = len(params) // 2 - 1
        for i in range(1, last):
            x = torch.bmm(self.activation(x), params[2 * i]).add_(params[2 * i + 1])
        return float32_layer(params[2 * last + 1], self.activation(x), params[2 * last]).squeeze(-1)


def float32_layer(bias: torch.Tensor, x: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """`baddbmm(bias, x, weight)` in float32 even under a bfloat16 autocast: Q values of hundreds keep the
    small differences the TD error is made of (bfloat16 spaces them 2 apart at 300). Negligible work: one
    output per member."""
    with torch.autocast(x.device.type, enabled=False):
        return torch.baddbmm(bias, x.float(), weight)
