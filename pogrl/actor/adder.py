"""The adder: one environment's steps to TrajectoryChunks (with context rows and a bootstrap row)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pogrl.proto import PROTOCOL_MAJOR, NDArray, TrajectoryChunk


@dataclass
class _Row:
    full: np.ndarray
    partial: np.ndarray
    acted_partial: bool
    action: np.ndarray | None = None
    log_prob: float = 0.0
    reward: float = 0.0
    terminated: bool = False
    truncated: bool = False


@dataclass
class EpisodeAdder:
    """Rows of the running episode since the last chunk, plus the last `context` rows before it.

    The last row is always the observation not yet acted on; it becomes the chunk's bootstrap row.
    """

    run_id: str
    actor_id: str
    env_index: int
    context: int  # rows repeated at the head of each chunk (the history length)
    max_rows: int  # new rows after which a chunk is cut
    episode_id: int = -1
    _step: int = 0  # episode step index of the first pending new row
    _context_rows: list[_Row] = field(default_factory=list)
    _rows: list[_Row] = field(default_factory=list)
    policy_state: np.ndarray | None = None  # recurrent policies: the (h, c) before the first pending row

    @property
    def pending(self) -> int:
        """New rows acted on and not yet sent."""
        return max(0, len(self._rows) - 1)

    def start(self, episode_id: int, full: np.ndarray, partial: np.ndarray, acted_partial: bool) -> None:
        self.episode_id = episode_id
        self._step = 0
        self._context_rows = []
        self._rows = [_Row(full, partial, acted_partial)]

    def add(
        self,
        action: np.ndarray,
        log_prob: float,
        reward: float,
        terminated: bool,
        truncated: bool,
        next_full: np.ndarray,
        next_partial: np.ndarray,
        next_acted_partial: bool,
        policy_version: int,
        seq: int,
    ) -> TrajectoryChunk | None:
        """Record the action on the pending observation; a chunk when the episode ends or is long."""
        row = self._rows[-1]
        row.action, row.log_prob, row.reward = action, log_prob, reward
        row.terminated, row.truncated = terminated, truncated
        self._rows.append(_Row(next_full, next_partial, next_acted_partial))
        if terminated or truncated or self.pending >= self.max_rows:
            return self.flush(policy_version, seq)
        return None

    def flush(self, policy_version: int, seq: int) -> TrajectoryChunk | None:
        """A chunk of the pending rows (None if there are none); the episode goes on after it."""
        if self.pending == 0:
            return None
        rows = self._context_rows + self._rows
        acted = rows[:-1]
        n_context = len(self._context_rows)
        chunk = TrajectoryChunk(
            v=PROTOCOL_MAJOR,
            run_id=self.run_id,
            actor_id=self.actor_id,
            env_index=self.env_index,
            episode_id=self.episode_id,
            seq=seq,
            policy_version=policy_version,
            first_step=self._step,
            n_context=n_context,
            full_obs=NDArray.from_numpy(np.stack([r.full for r in rows]).astype(np.float32)),
            partial_obs=NDArray.from_numpy(np.stack([r.partial for r in rows]).astype(np.float32)),
            acted_partial=NDArray.from_numpy(np.array([r.acted_partial for r in rows], dtype=bool)),
            actions=NDArray.from_numpy(np.stack([r.action for r in acted if r.action is not None])),
            log_probs=NDArray.from_numpy(np.array([r.log_prob for r in acted], dtype=np.float32)),
            rewards=NDArray.from_numpy(np.array([r.reward for r in acted], dtype=np.float32)),
            terminated=NDArray.from_numpy(np.array([r.terminated for r in acted], dtype=bool)),
            truncated=NDArray.from_numpy(np.array([r.truncated for r in acted], dtype=bool)),
            policy_state=None if self.policy_state is None else NDArray.from_numpy(self.policy_state),
        )
        self.policy_state = None
        self._step += self.pending
        self._context_rows = acted[-self.context :] if self.context else []
        self._rows = self._rows[-1:]
        return chunk
