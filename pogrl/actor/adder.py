"""The adder: every environment's steps to TrajectoryChunks (with context rows and a bootstrap row)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pogrl.proto import PROTOCOL_MAJOR, ProtocolError, TrajectoryChunk
from pogrl.proto.unchecked import unchecked_array, unchecked_chunk


def _check_finite(*rows: tuple[str, np.ndarray, np.dtype]) -> None:
    """What the chunks' checks would find in (name, values, stored dtype) rows, found as the rows are
    written (chunks are built unchecked): NaN or infinity in a float array, overflow of the cast
    included. One pass over all of them."""
    floats = [np.asarray(values, stored).ravel() for _, values, stored in rows if stored.kind == "f"]
    if not floats or np.isfinite(np.concatenate(floats)).all():
        return
    bad = [name for name, values, stored in rows
           if stored.kind == "f" and not np.isfinite(np.asarray(values, stored)).all()]
    raise ProtocolError("nonfinite", f"{', '.join(bad)} holds NaN or infinity")


def _ragged(envs: np.ndarray, counts: np.ndarray, capacity: int) -> np.ndarray:
    """Flat indices (environment * capacity + row) of rows 0..counts[j]-1 of each envs[j], in order."""
    starts = np.cumsum(counts) - counts
    return np.repeat(envs * capacity - starts, counts) + np.arange(int(starts[-1] + counts[-1]) if len(counts) else 0)


def _rows(array: np.ndarray, flat: np.ndarray) -> np.ndarray:
    """The rows of an [envs, capacity, ...] array at flat indices (np.take: several times faster than
    indexing by (environment, row) pairs)."""
    return array.reshape(-1, *array.shape[2:]).take(flat, axis=0)


@dataclass(frozen=True)
class Segments:
    """Chunks of several environments as one set of arrays (what a TrajectoryBulk carries): per segment
    its environment, episode, first step, context rows and rows (context included, bootstrap row not); the
    per-row arrays concatenated, and the observation arrays with each segment's bootstrap row."""

    env_index: np.ndarray
    episode_id: np.ndarray
    first_step: np.ndarray
    n_context: np.ndarray
    rows: np.ndarray
    full_obs: np.ndarray
    partial_obs: np.ndarray
    acted_partial: np.ndarray
    actions: np.ndarray
    log_probs: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    policy_state: np.ndarray | None

    @property
    def n_rows(self) -> int:
        return len(self.rewards)


class VectorAdder:
    """Per environment, the rows of its running episode since its last chunk, plus the last `context`
    rows before them; fed once per vector step with whole arrays.

    The last row of an environment is always the observation not yet acted on; it becomes its
    chunk's bootstrap row. Rows live in arrays of [num_envs, context + max_rows + 1, ...]: rows
    0..n_context-1 of an environment are its context, the rest its rows since its last chunk, so a
    chunk is a slice of each array. Chunks come in environment order, numbered from the `seq` given.
    Every row is checked for finiteness as it is written, so chunks are built without their checks
    (`pogrl.proto.unchecked`; a receiver's decode runs them all).
    """

    def __init__(self, run_id: str, actor_id: str, num_envs: int, context: int, max_rows: int) -> None:
        self.run_id, self.actor_id = run_id, actor_id
        self.num_envs = num_envs
        self.context = context  # rows repeated at the head of each chunk (the history length)
        self.max_rows = max_rows  # new rows after which a chunk is cut
        rows = self.capacity
        self.episode_ids = np.full(num_envs, -1, np.int64)
        self._envs = np.arange(num_envs)
        self._step = np.zeros(num_envs, np.int64)  # episode step index of the first pending new row
        self._n_context = np.zeros(num_envs, np.int64)  # context rows at the head of the arrays
        self._n = np.zeros(num_envs, np.int64)  # rows after the context, the last one not acted on yet
        self._full: np.ndarray | None = None  # float32 [envs, rows, *obs_shape], allocated at the first start
        self._partial: np.ndarray | None = None
        self._actions: np.ndarray | None = None  # allocated at the first actions (their dtype)
        self._acted = np.zeros((num_envs, rows), bool)
        self._log_probs = np.zeros((num_envs, rows), np.float32)
        self._rewards = np.zeros((num_envs, rows), np.float32)
        self._terminated = np.zeros((num_envs, rows), bool)
        self._truncated = np.zeros((num_envs, rows), bool)
        self._states: np.ndarray | None = None  # recurrent: [envs, 4, hidden] (h, c) before the first pending row
        self._has_state = np.zeros(num_envs, bool)
        self.bulk = False  # add and flush put Segments (for a TrajectoryBulk) in `taken` instead of making chunks
        self.taken: list[Segments] = []
        self._taken_rows = 0

    @property
    def capacity(self) -> int:
        return self.context + self.max_rows + 1

    @property
    def pending(self) -> np.ndarray:
        """[num_envs] new rows acted on and not yet sent."""
        return np.maximum(self._n - 1, 0)

    def start(self, envs: np.ndarray, episode_ids: np.ndarray, full: np.ndarray, partial: np.ndarray,
              acted_partial: np.ndarray) -> None:
        """Start episodes `episode_ids` of environments `envs` at their first views ([m, ...] arrays)."""
        if self._full is None:
            self._full = np.zeros((self.num_envs, self.capacity, *np.shape(full)[1:]), np.float32)
            self._partial = np.zeros_like(self._full)
        assert self._partial is not None
        self.episode_ids[envs] = episode_ids
        self._step[envs], self._n_context[envs], self._n[envs] = 0, 0, 1
        self._full[envs, 0], self._partial[envs, 0], self._acted[envs, 0] = full, partial, acted_partial
        _check_finite(("full_obs", full, self._full.dtype), ("partial_obs", partial, self._partial.dtype))

    def set_policy_states(self, states: np.ndarray) -> None:
        """Recurrent policies: [num_envs, 4, hidden] states before each environment's next action, kept for
        the environments with no pending row (the state their next chunk starts from)."""
        if self._states is None:
            self._states = np.zeros_like(states)
        fresh = self._n <= 1
        self._states[fresh] = states[fresh]
        self._has_state |= fresh
        _check_finite(("policy_state", states[fresh], self._states.dtype))

    def add(self, actions: np.ndarray, log_probs: np.ndarray, rewards: np.ndarray, terminated: np.ndarray,
            truncated: np.ndarray, next_full: np.ndarray, next_partial: np.ndarray, next_acted_partial: np.ndarray,
            policy_version: int, seq: int) -> list[TrajectoryChunk]:
        """Record every environment's action on its pending observation; the chunks of the environments
        whose episode ended or whose pending rows reached `max_rows`, numbered from `seq`."""
        assert self._full is not None
        assert self._partial is not None
        envs, row = self._envs, self._n_context + self._n - 1
        if self._actions is None:
            actions = np.asarray(actions)
            self._actions = np.zeros((self.num_envs, self.capacity, *actions.shape[1:]), actions.dtype)
        self._actions[envs, row] = actions
        self._log_probs[envs, row], self._rewards[envs, row] = log_probs, rewards
        self._terminated[envs, row], self._truncated[envs, row] = terminated, truncated
        nxt = row + 1
        self._full[envs, nxt], self._partial[envs, nxt] = next_full, next_partial
        self._acted[envs, nxt] = next_acted_partial
        _check_finite(("actions", actions, self._actions.dtype), ("log_probs", log_probs, self._log_probs.dtype),
                      ("rewards", rewards, self._rewards.dtype), ("full_obs", next_full, self._full.dtype),
                      ("partial_obs", next_partial, self._partial.dtype))
        self._n += 1
        ended = np.asarray(terminated) | np.asarray(truncated)
        due = ended | (self._n - 1 >= self.max_rows)
        if not due.any():
            return []
        if self.bulk:
            envs = np.flatnonzero(due)
            self._put(self.segments(envs, ended[envs]))
            return []
        return [self._chunk(i, policy_version, seq + k, bool(ended[i]))
                for k, i in enumerate(np.flatnonzero(due).tolist())]

    def flush(self, policy_version: int, seq: int) -> list[TrajectoryChunk]:
        """Chunks of every environment's pending rows (none for an environment without any), numbered from
        `seq` (bulk mode: their Segments go to `taken`); the episodes go on after them."""
        envs = np.flatnonzero(self._n > 1)
        if self.bulk:
            if len(envs):
                self._put(self.segments(envs, np.zeros(len(envs), bool)))
            return []
        return [self._chunk(i, policy_version, seq + k) for k, i in enumerate(envs.tolist())]

    def _put(self, segments: Segments) -> None:
        self.taken.append(segments)
        self._taken_rows += segments.n_rows

    def take(self, at_least: int = 1) -> list[Segments]:
        """The taken Segments, once they hold `at_least` rows (else none, and they stay)."""
        if not self.taken or self._taken_rows < at_least:
            return []
        taken, self.taken, self._taken_rows = self.taken, [], 0
        return taken

    def segments(self, envs: np.ndarray, ended: np.ndarray) -> Segments:
        """The pending rows of environments `envs` (ascending) as one set of arrays, as their chunks would
        carry them, gathered in one pass per array; afterwards as `_chunk` leaves each environment."""
        assert self._full is not None
        assert self._partial is not None
        assert self._actions is not None
        n_context, n = self._n_context[envs], self._n[envs]
        obs_rows = _ragged(envs, n_context + n, self.capacity)
        rows = _ragged(envs, n_context + n - 1, self.capacity)
        states = None
        if self._states is not None:
            states = self._states[envs]
            self._has_state[envs] = False
        segments = Segments(
            env_index=envs.astype(np.int64), episode_id=self.episode_ids[envs], first_step=self._step[envs],
            n_context=n_context, rows=n_context + n - 1,
            full_obs=_rows(self._full, obs_rows), partial_obs=_rows(self._partial, obs_rows),
            acted_partial=_rows(self._acted, obs_rows), actions=_rows(self._actions, rows),
            log_probs=_rows(self._log_probs, rows), rewards=_rows(self._rewards, rows),
            terminated=_rows(self._terminated, rows), truncated=_rows(self._truncated, rows),
            policy_state=states,
        )
        self._step[envs] += n - 1
        self._n_context[envs[ended]], self._n[envs[ended]] = 0, 0
        self._keep_context(envs[~ended])
        return segments

    def _keep_context(self, envs: np.ndarray) -> None:
        """After their chunk, the newest min(context, acted) acted rows of `envs` and their bootstrap row move
        to the head of the arrays (what `_chunk` does one environment at a time)."""
        if not len(envs):
            return
        acted = self._n_context[envs] + self._n[envs] - 1
        keep = np.minimum(self.context, acted)
        dst = _ragged(envs, keep + 1, self.capacity)
        src = dst + np.repeat(acted - keep, keep + 1)
        for array in (self._full, self._partial, self._acted, self._actions, self._log_probs, self._rewards,
                      self._terminated, self._truncated):
            assert array is not None
            flat = array.reshape(-1, *array.shape[2:])  # a view: the arrays are contiguous
            flat[dst] = flat.take(src, axis=0)
        self._n_context[envs], self._n[envs] = keep, 1

    def _chunk(self, i: int, policy_version: int, seq: int, ended: bool = False) -> TrajectoryChunk:
        """The chunk of environment i's pending rows; nothing is kept after it if `ended` (the next call
        for i is `start`), else its newest rows become the next chunk's context."""
        assert self._full is not None
        assert self._partial is not None
        assert self._actions is not None
        n_context, n = int(self._n_context[i]), int(self._n[i])
        rows = n_context + n  # with the bootstrap row
        acted = rows - 1
        state = None
        if self._has_state[i]:
            assert self._states is not None
            state = unchecked_array(self._states[i])
            self._has_state[i] = False
        first_step = int(self._step[i])
        chunk = unchecked_chunk(
            v=PROTOCOL_MAJOR,
            run_id=self.run_id,
            actor_id=self.actor_id,
            env_index=i,
            episode_id=int(self.episode_ids[i]),
            seq=seq,
            policy_version=policy_version,
            first_step=first_step,
            n_context=n_context,
            full_obs=unchecked_array(self._full[i, :rows]),
            partial_obs=unchecked_array(self._partial[i, :rows]),
            acted_partial=unchecked_array(self._acted[i, :rows]),
            actions=unchecked_array(self._actions[i, :acted]),
            log_probs=unchecked_array(self._log_probs[i, :acted]),
            rewards=unchecked_array(self._rewards[i, :acted]),
            terminated=unchecked_array(self._terminated[i, :acted]),
            truncated=unchecked_array(self._truncated[i, :acted]),
            policy_state=state,
        )
        self._step[i] = first_step + n - 1
        if ended:
            self._n_context[i], self._n[i] = 0, 0
            return chunk
        keep = min(self.context, acted)  # the newest acted rows become the context, then the bootstrap row
        for array in (self._full, self._partial, self._acted, self._actions, self._log_probs, self._rewards,
                      self._terminated, self._truncated):
            array[i, : keep + 1] = array[i, acted - keep : rows].copy()
        self._n_context[i], self._n[i] = keep, 1
        return chunk
