"""A recurrent policy: an LSTM over the newest frame (flag, observation, previous action)."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn
from torch.distributions import Categorical, Distribution, Independent, Normal

from pogrl.proto import PolicySpec

State = tuple[torch.Tensor, torch.Tensor]  # (h, c), each [n, lstm_hidden]


class RecurrentPolicyNet(nn.Module):
    """What actors run. `spec.input_dim` is one frame, `spec.lstm_hidden` the LSTM size."""

    def __init__(self, spec: PolicySpec) -> None:
        super().__init__()
        if spec.lstm_hidden < 1 or spec.kind == "squashed_gaussian":
            raise ValueError(f"a recurrent policy needs lstm_hidden > 0 and kind categorical or gaussian, got {spec}")
        self.spec = spec
        self.lstm = nn.LSTM(spec.input_dim, spec.lstm_hidden, batch_first=True)
        self.head = nn.Linear(spec.lstm_hidden, spec.action_dim)
        nn.init.orthogonal_(self.head.weight, gain=0.01)
        nn.init.zeros_(self.head.bias)
        if spec.kind == "gaussian":
            self.log_std = nn.Parameter(torch.zeros(spec.action_dim))

    def initial_state(self, n: int) -> State:
        zeros = torch.zeros(n, self.spec.lstm_hidden)
        return zeros, zeros.clone()

    def features(self, frames: torch.Tensor, state: State) -> tuple[torch.Tensor, State]:
        """LSTM outputs [n, T, hidden] over frames [n, T, frame_dim] from state; and the last state."""
        out, (h, c) = self.lstm(frames, (state[0].unsqueeze(0).contiguous(), state[1].unsqueeze(0).contiguous()))
        return out, (h.squeeze(0), c.squeeze(0))

    def distribution(self, features: torch.Tensor) -> Distribution:
        out = self.head(features)
        if self.spec.kind == "categorical":
            return Categorical(logits=out)
        return Independent(Normal(out, self.log_std.exp().expand_as(out)), 1)


class RecurrentActorCritic(nn.Module):
    """The policy and a value head on the same LSTM features (trained together)."""

    def __init__(self, spec: PolicySpec) -> None:
        super().__init__()
        self.policy = RecurrentPolicyNet(spec)
        self.value_head = nn.Linear(spec.lstm_hidden, 1)
        nn.init.orthogonal_(self.value_head.weight, gain=float(np.sqrt(1.0)))
        nn.init.zeros_(self.value_head.bias)

    def values(self, features: torch.Tensor) -> torch.Tensor:
        return self.value_head(features).squeeze(-1)
