"""Policy and value networks shared by the learner and the acting policy."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch import nn
from torch.distributions import Categorical, Distribution, Independent, Normal

from pogrl.proto import NDArray, PolicySpec

_ACTIVATIONS: dict[str, type[nn.Module]] = {"tanh": nn.Tanh, "relu": nn.ReLU}


def mlp(in_dim: int, hidden: Sequence[int], activation: str, out_dim: int, out_gain: float) -> nn.Sequential:
    """An MLP with orthogonal initialisation (sqrt 2 on hidden layers, `out_gain` on the output)."""
    layers: list[nn.Module] = []
    width = in_dim
    for size in hidden:
        linear = nn.Linear(width, size)
        nn.init.orthogonal_(linear.weight, gain=float(np.sqrt(2.0)))
        nn.init.zeros_(linear.bias)
        layers += [linear, _ACTIVATIONS[activation]()]
        width = size
    head = nn.Linear(width, out_dim)
    nn.init.orthogonal_(head.weight, gain=out_gain)
    nn.init.zeros_(head.bias)
    layers.append(head)
    return nn.Sequential(*layers)


class PolicyNet(nn.Module):
    """A categorical (logits) or diagonal Gaussian (mean, state-independent log std) policy."""

    def __init__(self, spec: PolicySpec) -> None:
        super().__init__()
        self.spec = spec
        self.body = mlp(spec.input_dim, spec.hidden, spec.activation, spec.action_dim, out_gain=0.01)
        if spec.kind == "gaussian":
            self.log_std = nn.Parameter(torch.zeros(spec.action_dim))

    def distribution(self, inputs: torch.Tensor) -> Distribution:
        out = self.body(inputs)
        if self.spec.kind == "categorical":
            return Categorical(logits=out)
        return Independent(Normal(out, self.log_std.exp().expand_as(out)), 1)


class ValueNet(nn.Module):
    def __init__(self, input_dim: int, hidden: Sequence[int], activation: str) -> None:
        super().__init__()
        self.body = mlp(input_dim, hidden, activation, 1, out_gain=1.0)

    def forward(self, inputs: torch.Tensor) -> torch.Tensor:
        return self.body(inputs).squeeze(-1)


def tensors_from_module(module: nn.Module) -> dict[str, NDArray]:
    return {name: NDArray.from_numpy(t.detach().cpu().numpy()) for name, t in module.state_dict().items()}


def load_tensors(module: nn.Module, tensors: dict[str, NDArray]) -> None:
    """Load wire tensors; a missing, extra or misshapen tensor raises ValueError."""
    state = {name: torch.from_numpy(array.to_numpy().copy()) for name, array in tensors.items()}
    expected = module.state_dict()
    if set(state) != set(expected):
        raise ValueError(f"weights have tensors {sorted(state)}, the network needs {sorted(expected)}")
    for name, tensor in state.items():
        if tensor.shape != expected[name].shape:
            raise ValueError(f"tensor {name} has shape {list(tensor.shape)}, expected {list(expected[name].shape)}")
    module.load_state_dict(state)
