"""Generalised advantage estimation over one episode segment."""

from __future__ import annotations

import numpy as np


def gae(
    rewards: np.ndarray, values: np.ndarray, last_value: float, terminated: bool, gamma: float, lam: float
) -> tuple[np.ndarray, np.ndarray]:
    """Advantages and value targets for a segment of one episode.

    rewards and values are [n]; last_value is V of the observation after the last step, used
    unless the last step terminated the episode (a truncation or a cut bootstraps).
    """
    n = len(rewards)
    next_values = np.empty(n, dtype=np.float64)
    next_values[:-1] = values[1:]
    next_values[-1] = 0.0 if terminated else last_value
    deltas = rewards + gamma * next_values - values
    advantages = np.empty(n, dtype=np.float64)
    running = 0.0
    for t in range(n - 1, -1, -1):
        running = deltas[t] + gamma * lam * running
        advantages[t] = running
    return advantages.astype(np.float32), (advantages + values).astype(np.float32)
