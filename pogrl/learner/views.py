"""Which view of a chunk the learner trains on."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from pogrl.proto import TrajectoryChunk

View = Literal["acted", "full", "partial"]
CriticView = Literal["same", "full"]  # "full": an asymmetric critic, the value/Q function sees the full view


def chunk_view(
    chunk: TrajectoryChunk, view: View, flags: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(observations [rows+1, dim], partial flags [rows+1]) of the chosen view.

    `flags`, when given, overrides the view row by row (True: partial).
    """
    full, partial = chunk.full_obs.to_numpy(), chunk.partial_obs.to_numpy()
    if flags is None:
        if view == "full":
            return full, np.zeros(len(full), dtype=bool)
        if view == "partial":
            return partial, np.ones(len(full), dtype=bool)
        flags = chunk.acted_partial.to_numpy()
    return np.where(flags[:, None], partial, full), flags


def relabel_flags(chunks: Sequence[TrajectoryChunk], p_partial: float, rng: np.random.Generator) -> list[np.ndarray]:
    """Per-row partial flags making exactly round(n * p_partial) of the n new rows partial.

    This is the paper's Algorithm 1 for batch methods. Context and bootstrap rows are drawn
    independently with the same probability; a context row that is also a new row of another
    chunk in the batch may get a different draw there.
    """
    total = sum(chunk.n_new for chunk in chunks)
    chosen = np.zeros(total, dtype=bool)
    chosen[rng.choice(total, size=round(total * p_partial), replace=False)] = True
    flags, offset = [], 0
    for chunk in chunks:
        rows = rng.random(chunk.n_rows + 1) < p_partial
        rows[chunk.n_context : chunk.n_rows] = chosen[offset : offset + chunk.n_new]
        offset += chunk.n_new
        flags.append(rows)
    return flags
