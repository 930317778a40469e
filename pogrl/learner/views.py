"""Which view of a chunk the learner trains on."""

from __future__ import annotations

from typing import Literal

import numpy as np

from pogrl.proto import TrajectoryChunk

View = Literal["acted", "full", "partial"]


def chunk_view(chunk: TrajectoryChunk, view: View) -> tuple[np.ndarray, np.ndarray]:
    """(observations [rows+1, dim], partial flags [rows+1]) of the chosen view."""
    full, partial = chunk.full_obs.to_numpy(), chunk.partial_obs.to_numpy()
    if view == "full":
        return full, np.zeros(len(full), dtype=bool)
    if view == "partial":
        return partial, np.ones(len(full), dtype=bool)
    flags = chunk.acted_partial.to_numpy()
    return np.where(flags[:, None], partial, full), flags
