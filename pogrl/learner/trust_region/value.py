"""Value-function regression after a policy step: Adam on shuffled minibatches, no partial batch."""

from __future__ import annotations

import torch
from torch import nn


def fit_value(
    value: nn.Module,
    optimizer: torch.optim.Optimizer,
    inputs: torch.Tensor,
    targets: torch.Tensor,
    epochs: int,
    minibatch: int,
    generator: torch.Generator,
) -> float:
    """`epochs` passes of minibatch MSE steps; returns the mean minibatch loss of the last pass.

    As the reference's `dataset.iterbatches(..., include_final_partial_batch=False)`, a batch
    smaller than `minibatch` is still used once as a whole so that tiny batches train too.
    """
    n = len(inputs)
    size = min(minibatch, n)
    losses: list[float] = []
    for _ in range(epochs):
        order = torch.randperm(n, generator=generator)
        losses = []
        for start in range(0, n - size + 1, size):
            idx = order[start : start + size]
            loss = (value(inputs[idx]) - targets[idx]).pow(2).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            losses.append(loss.item())
    return sum(losses) / max(1, len(losses))
