"""Value-function regression after a policy step: Adam on shuffled minibatches, no partial batch."""

from __future__ import annotations

import torch
from torch import nn

from pogrl.learner.trust_region.numpy_regression import adam_settings, fit_mlp_numpy, mlp_layers


def fit_value(
    value: nn.Module,
    optimizer: torch.optim.Optimizer,
    inputs: torch.Tensor,
    targets: torch.Tensor,
    epochs: int,
    minibatch: int,
    generator: torch.Generator,
    use_numpy: bool = True,
) -> float:
    """`epochs` passes of minibatch MSE steps; returns the mean minibatch loss of the last pass.

    As the reference's `dataset.iterbatches(..., include_final_partial_batch=False)`, a batch
    smaller than `minibatch` is still used once as a whole so that tiny batches train too. A plain
    MLP with a plain Adam is fitted in numpy (the same steps, several times faster at this size);
    anything else, or `use_numpy=False`, in torch.
    """
    n = len(inputs)
    size = min(minibatch, n)
    orders = [torch.randperm(n, generator=generator) for _ in range(epochs)]
    layers, settings = mlp_layers(value), adam_settings(optimizer)
    if use_numpy and layers is not None and settings is not None and inputs.dtype == torch.float32:
        return fit_mlp_numpy(layers, optimizer, settings, inputs.detach().numpy(), targets.detach().numpy(),
                             [order.numpy() for order in orders], size)
    losses: list[torch.Tensor] = []
    for order in orders:
        losses = []
        for start in range(0, n - size + 1, size):
            idx = order[start : start + size]
            loss = (value(inputs[idx]) - targets[idx]).pow(2).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            losses.append(loss.detach())
    return float(torch.stack(losses).mean()) if losses else 0.0
