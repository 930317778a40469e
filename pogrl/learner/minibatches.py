"""Epochs of shuffled minibatches: the loop PPO and PPO-LSTM share."""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch import nn


def minibatch_epochs(
    n: int,
    minibatches: int,
    epochs: int,
    generator: torch.Generator,
    loss_fn: Callable[[torch.Tensor], tuple[torch.Tensor, dict[str, float]]],
    model: nn.Module,
    optimizer: torch.optim.Optimizer,
    max_grad_norm: float,
    grad_hook: Callable[[torch.optim.Optimizer], None] | None = None,
) -> dict[str, float]:
    """One optimiser step per minibatch of the n indices (a last batch may hold fewer than
    `minibatches`); the mean of each diagnostic over the last epoch. `grad_hook` runs between backward
    and clipping (a learner group averages the gradients there)."""
    minibatches = max(1, min(minibatches, n))
    size = max(1, n // minibatches)
    last_epoch: list[dict[str, float]] = []
    for epoch in range(epochs):
        order = torch.randperm(n, generator=generator)
        for start in range(0, size * minibatches, size):
            loss, info = loss_fn(order[start : start + size])
            optimizer.zero_grad()
            loss.backward()
            if grad_hook is not None:
                grad_hook(optimizer)
            torch.nn.utils.clip_grad_norm_(model.parameters(), max_grad_norm)
            optimizer.step()
            if epoch == epochs - 1:
                last_epoch.append(info)
    return {key: sum(info[key] for info in last_epoch) / len(last_epoch) for key in last_epoch[0]}
