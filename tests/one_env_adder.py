"""The real VectorAdder for one environment, with scalar arguments: episodes built row by row in tests."""

from __future__ import annotations

import numpy as np

from pogrl.actor.adder import VectorAdder
from pogrl.proto import TrajectoryChunk


class OneEnvAdder:
    def __init__(self, run_id: str, actor_id: str, context: int, max_rows: int) -> None:
        self.adder = VectorAdder(run_id, actor_id, 1, context, max_rows)

    def start(self, episode_id: int, full: np.ndarray, partial: np.ndarray, acted_partial: bool) -> None:
        self.adder.start(np.zeros(1, np.int64), np.array([episode_id]), np.asarray(full)[None],
                         np.asarray(partial)[None], np.array([acted_partial]))

    def add(self, action: np.ndarray | int | float, log_prob: float, reward: float, terminated: bool,
            truncated: bool, next_full: np.ndarray, next_partial: np.ndarray, next_acted_partial: bool,
            policy_version: int, seq: int) -> TrajectoryChunk | None:
        chunks = self.adder.add(np.asarray(action)[None], np.array([log_prob]), np.array([reward]),
                                np.array([terminated]), np.array([truncated]), np.asarray(next_full)[None],
                                np.asarray(next_partial)[None], np.array([next_acted_partial]), policy_version, seq)
        return chunks[0] if chunks else None

    def flush(self, policy_version: int, seq: int) -> TrajectoryChunk | None:
        chunks = self.adder.flush(policy_version, seq)
        return chunks[0] if chunks else None
