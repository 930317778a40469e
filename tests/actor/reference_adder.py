"""The per-environment adder that VectorAdder replaced, kept as the oracle VectorAdder must match chunk for chunk."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pogrl.proto import PROTOCOL_MAJOR, NDArray, TrajectoryChunk


@dataclass
class EpisodeAdder:
    """Rows of the running episode since the last chunk, plus the last `context` rows before it.

    The last row is always the observation not yet acted on; it becomes the chunk's bootstrap row.
    Rows live in arrays preallocated for `context + max_rows + 1` rows: rows 0..n_context-1 are the
    context, the rest the rows since the last chunk, so a chunk is a slice of each array.
    """

    run_id: str
    actor_id: str
    env_index: int
    context: int  # rows repeated at the head of each chunk (the history length)
    max_rows: int  # new rows after which a chunk is cut
    episode_id: int = -1
    policy_state: np.ndarray | None = None  # recurrent policies: the (h, c) before the first pending row
    _step: int = 0  # episode step index of the first pending new row
    _n_context: int = 0  # context rows at the head of the arrays
    _n: int = 0  # rows after the context, the last one not acted on yet
    _full: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.float32), repr=False)
    _partial: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.float32), repr=False)
    _actions: np.ndarray | None = field(default=None, repr=False)  # allocated at the first action (its dtype)
    _acted: np.ndarray = field(init=False, repr=False)
    _log_probs: np.ndarray = field(init=False, repr=False)
    _rewards: np.ndarray = field(init=False, repr=False)
    _terminated: np.ndarray = field(init=False, repr=False)
    _truncated: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        rows = self.capacity
        self._acted = np.zeros(rows, bool)
        self._log_probs = np.zeros(rows, np.float32)
        self._rewards = np.zeros(rows, np.float32)
        self._terminated = np.zeros(rows, bool)
        self._truncated = np.zeros(rows, bool)

    @property
    def capacity(self) -> int:
        return self.context + self.max_rows + 1

    @property
    def pending(self) -> int:
        """New rows acted on and not yet sent."""
        return max(0, self._n - 1)

    def start(self, episode_id: int, full: np.ndarray, partial: np.ndarray, acted_partial: bool) -> None:
        self.episode_id = episode_id
        self._step = 0
        self._n_context = 0
        self._n = 1
        if self._full.shape[1:] != np.shape(full):
            self._full = np.zeros((self.capacity, *np.shape(full)), np.float32)
            self._partial = np.zeros_like(self._full)
        self._full[0], self._partial[0], self._acted[0] = full, partial, acted_partial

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
        row = self._n_context + self._n - 1
        if self._actions is None:
            action = np.asarray(action)
            self._actions = np.zeros((self.capacity, *action.shape), action.dtype)
        self._actions[row] = action
        self._log_probs[row], self._rewards[row] = log_prob, reward
        self._terminated[row], self._truncated[row] = terminated, truncated
        nxt = row + 1
        self._full[nxt], self._partial[nxt], self._acted[nxt] = next_full, next_partial, next_acted_partial
        self._n += 1
        if terminated or truncated:
            return self.flush(policy_version, seq, ended=True)
        if self.pending >= self.max_rows:
            return self.flush(policy_version, seq)
        return None

    def flush(self, policy_version: int, seq: int, ended: bool = False) -> TrajectoryChunk | None:
        """A chunk of the pending rows (None if there are none); the episode goes on after it unless
        `ended` (then nothing is kept: the next call is `start`)."""
        pending = self.pending
        if pending == 0:
            return None
        assert self._actions is not None
        rows = self._n_context + self._n  # with the bootstrap row
        acted = rows - 1
        chunk = TrajectoryChunk(
            v=PROTOCOL_MAJOR,
            run_id=self.run_id,
            actor_id=self.actor_id,
            env_index=self.env_index,
            episode_id=self.episode_id,
            seq=seq,
            policy_version=policy_version,
            first_step=self._step,
            n_context=self._n_context,
            full_obs=NDArray.from_numpy(self._full[:rows]),
            partial_obs=NDArray.from_numpy(self._partial[:rows]),
            acted_partial=NDArray.from_numpy(self._acted[:rows]),
            actions=NDArray.from_numpy(self._actions[:acted]),
            log_probs=NDArray.from_numpy(self._log_probs[:acted]),
            rewards=NDArray.from_numpy(self._rewards[:acted]),
            terminated=NDArray.from_numpy(self._terminated[:acted]),
            truncated=NDArray.from_numpy(self._truncated[:acted]),
            policy_state=None if self.policy_state is None else NDArray.from_numpy(self.policy_state),
        )
        self.policy_state = None
        self._step += pending
        if ended:
            self._n_context, self._n = 0, 0
            return chunk
        keep = min(self.context, acted)  # the newest acted rows become the context, then the bootstrap row
        for array in (self._full, self._partial, self._acted, self._actions, self._log_probs, self._rewards,
                      self._terminated, self._truncated):
            array[: keep + 1] = array[acted - keep : rows].copy()
        self._n_context, self._n = keep, 1
        return chunk
