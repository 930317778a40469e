"""On-policy batches: chunks to a typed batch of histories, actions, advantages and targets."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
import torch

from pogrl.actor.history import HistoryLayout
from pogrl.learner.gae import gae
from pogrl.learner.views import View, chunk_view
from pogrl.proto import TrajectoryChunk


class RolloutBatch(NamedTuple):
    inputs: torch.Tensor  # [n, input_dim] histories
    actions: torch.Tensor  # [n] int64 or [n, action_dim] float32
    log_probs: torch.Tensor  # [n] under the acting policy
    advantages: torch.Tensor  # [n]
    returns: torch.Tensor  # [n] value targets
    values: torch.Tensor  # [n] value estimates at collection
    partial: torch.Tensor  # [n] bool: the sample's newest frame was partial

    @property
    def size(self) -> int:
        """Number of samples (len() of a NamedTuple counts its fields)."""
        return len(self.log_probs)

    def subset(self, idx: torch.Tensor) -> RolloutBatch:
        return RolloutBatch(*(field[idx] for field in self))


def segment_inputs(
    chunk: TrajectoryChunk, layout: HistoryLayout, view: View, flags: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Histories of the chunk's new rows plus its bootstrap row, and the new rows' flags."""
    obs, flags = chunk_view(chunk, view, flags)
    first = chunk.first_step - chunk.n_context
    histories = layout.build(obs, flags, chunk.actions.to_numpy(), first)
    return histories[chunk.n_context :], flags[chunk.n_context : -1]


def assemble(
    chunks: Sequence[TrajectoryChunk],
    layout: HistoryLayout,
    view: View,
    value_fn: Callable[[torch.Tensor], torch.Tensor],
    gamma: float,
    lam: float,
    flags: Sequence[np.ndarray] | None = None,
) -> RolloutBatch:
    """One batch from chunks; values for every new row and bootstrap row in one forward pass.

    `flags` (one array of rows+1 per chunk) overrides the view row by row, see `relabel_flags`.
    """
    overrides = flags if flags is not None else [None] * len(chunks)
    segments = [segment_inputs(c, layout, view, f) for c, f in zip(chunks, overrides, strict=True)]
    all_inputs = torch.from_numpy(np.concatenate([inputs for inputs, _ in segments]))
    with torch.no_grad():
        all_values = value_fn(all_inputs).numpy().astype(np.float64)
    inputs, advantages, returns, values = [], [], [], []
    offset = 0
    for chunk, (segment, _) in zip(chunks, segments, strict=True):
        n = chunk.n_new
        seg_values = all_values[offset : offset + n]
        last_value = float(all_values[offset + n])
        terminated = bool(chunk.terminated.to_numpy()[-1])
        rewards = chunk.rewards.to_numpy()[chunk.n_context :].astype(np.float64)
        adv, ret = gae(rewards, seg_values, last_value, terminated, gamma, lam)
        inputs.append(segment[:n])
        advantages.append(adv)
        returns.append(ret)
        values.append(seg_values.astype(np.float32))
        offset += n + 1
    actions = np.concatenate([chunk.actions.to_numpy()[chunk.n_context :] for chunk in chunks])
    log_probs = np.concatenate([chunk.log_probs.to_numpy()[chunk.n_context :] for chunk in chunks])
    partial = np.concatenate([flags for _, flags in segments])
    return RolloutBatch(
        inputs=torch.from_numpy(np.concatenate(inputs)),
        actions=torch.from_numpy(actions.copy()),
        log_probs=torch.from_numpy(log_probs.copy()),
        advantages=torch.from_numpy(np.concatenate(advantages)),
        returns=torch.from_numpy(np.concatenate(returns)),
        values=torch.from_numpy(np.concatenate(values)),
        partial=torch.from_numpy(partial.copy()),
    )
