"""What a decoded chunk must mean before the learner counts it: the run's task, never the peer, sets the sizes.

The decoder checks form (dtypes, consistent row counts, finiteness); `ChunkCheck` checks meaning against
the run: observation width, action type and range, the row and context limits actors keep, the task's
time limit, the recurrent state's size, and that the chunk names the actor whose key it came on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pogrl.policy.history import HistoryLayout
from pogrl.proto import ProtocolError, TrajectoryBulk, TrajectoryChunk

ENVELOPE_BYTES = 4096  # a chunk's field names, ids and array headers, generously
BOUNDS_SLACK = 1e-5  # relative: a squashed action rescaled to [low, high] in float32 may land just outside


@dataclass(frozen=True)
class ChunkCheck:
    layout: HistoryLayout  # observation width and the action space's size and kind
    chunk_rows: int  # an actor cuts a chunk at this many new rows
    context_rows: int  # a chunk repeats min(first_step, this) rows before its new ones (the history length)
    lstm_hidden: int = 0  # > 0: chunks carry a [4, lstm_hidden] policy state; 0: none
    action_bounds: tuple[np.ndarray, np.ndarray] | None = None  # squashed actions (SAC) lie in [low, high]
    max_episode_steps: int | None = None  # the task's time limit; None: episodes may run on
    envs: int = 1  # environments per actor: a bulk holds at most bulk_rows of them

    @property
    def max_bytes(self) -> int:
        """Twice the encoded size of the largest chunk an actor of the run makes: larger payloads are
        refused before they are copied or decoded."""
        rows = self.chunk_rows + self.context_rows
        action_bytes = 8 if self.layout.discrete else 4 * self.layout.action_dim
        arrays = (2 * 4 * self.layout.obs_dim + 1) * (rows + 1) + (action_bytes + 10) * rows + 16 * self.lstm_hidden
        return 2 * (arrays + ENVELOPE_BYTES)

    @property
    def bulk_rows(self) -> int:
        """Rows of the largest bulk an actor of the run sends: it cuts one once its rows reach
        chunk_rows * envs, after a vector step that adds at most one chunk per environment."""
        return self.envs * (2 * self.chunk_rows + self.context_rows)

    @property
    def max_bulk_bytes(self) -> int:
        """Twice the encoded size of the largest bulk (every row a segment of its own at worst)."""
        rows = self.bulk_rows
        action_bytes = 8 if self.layout.discrete else 4 * self.layout.action_dim
        per_row = 2 * (2 * 4 * self.layout.obs_dim + 1) + action_bytes + 10 + 4 * 8 + 16 * 4 * self.lstm_hidden
        return 2 * (rows * per_row + ENVELOPE_BYTES)

    def check(self, chunk: TrajectoryChunk | TrajectoryBulk, key_actor: str | None = None) -> None:
        """Raise ProtocolError (spec, action_range, episode or key) for a chunk or bulk this run cannot have made."""
        if key_actor is not None and chunk.actor_id != key_actor:
            raise ProtocolError("key", f"chunk names actor {chunk.actor_id!r} but arrived on {key_actor!r}'s key")
        if isinstance(chunk, TrajectoryBulk):
            self._check_bulk(chunk)
        else:
            self._check_rows(chunk)
        self._check_shapes(chunk)
        self._check_actions(chunk)

    def _check_bulk(self, bulk: TrajectoryBulk) -> None:
        """`_check_rows` for every segment at once, and the bulk's own size."""
        if bulk.n_rows > self.bulk_rows:
            raise ProtocolError("episode", f"{bulk.n_rows} rows > {self.bulk_rows}, the most a bulk of the run holds")
        first, context = bulk.first_step.to_numpy(), bulk.n_context.to_numpy()
        new = np.diff(bulk.offsets.to_numpy()) - context
        if (new > self.chunk_rows).any():
            raise ProtocolError("episode", f"a segment of {new.max()} new rows > chunk_rows {self.chunk_rows}")
        if (context != np.minimum(first, self.context_rows)).any():
            raise ProtocolError("episode", f"a segment's context rows differ from the {self.context_rows} frames "
                                           "of history its step needs")
        if self.max_episode_steps is not None and (first + new > self.max_episode_steps).any():
            raise ProtocolError("episode", f"a segment past the time limit of {self.max_episode_steps} steps")

    def _check_rows(self, chunk: TrajectoryChunk) -> None:
        if chunk.n_new > self.chunk_rows:
            raise ProtocolError("episode", f"{chunk.n_new} new rows > chunk_rows {self.chunk_rows}")
        context = min(chunk.first_step, self.context_rows)  # every actor repeats exactly this many rows
        if chunk.n_context != context:
            raise ProtocolError("episode", f"{chunk.n_context} context rows at step {chunk.first_step}; the history "
                                           f"of {self.context_rows} frames needs {context}")
        end = chunk.first_step + chunk.n_new
        if self.max_episode_steps is not None and end > self.max_episode_steps:
            raise ProtocolError("episode", f"steps up to {end} in an episode of at most {self.max_episode_steps}")

    def _check_shapes(self, chunk: TrajectoryChunk | TrajectoryBulk) -> None:
        width = chunk.full_obs.shape[1]
        if width != self.layout.obs_dim:
            raise ProtocolError("spec", f"observations of {width} dims, the task's have {self.layout.obs_dim}")
        state = chunk.policy_state
        if self.lstm_hidden and (state is None or state.shape[-1] != self.lstm_hidden):
            shape = None if state is None else state.shape
            raise ProtocolError("spec", f"policy_state {shape}, the run's LSTM needs [4, {self.lstm_hidden}]")
        if not self.lstm_hidden and state is not None:
            raise ProtocolError("spec", "a policy_state for a feed-forward policy")

    def _check_actions(self, chunk: TrajectoryChunk | TrajectoryBulk) -> None:
        actions = chunk.actions
        if self.layout.discrete:
            if actions.dtype != "int64":
                raise ProtocolError("spec", f"{actions.dtype} actions for a discrete action space")
            values = actions.to_numpy()
            if values.size and (values.min() < 0 or values.max() >= self.layout.action_dim):
                raise ProtocolError("action_range", f"actions in [{values.min()}, {values.max()}], the task has "
                                                    f"{self.layout.action_dim}")
            return
        if actions.dtype != "float32" or actions.shape[1] != self.layout.action_dim:
            raise ProtocolError("spec", f"actions {actions.dtype}{actions.shape}, the task's are float32 "
                                        f"[rows, {self.layout.action_dim}]")
        if self.action_bounds is not None:
            low, high = self.action_bounds
            slack = BOUNDS_SLACK * np.maximum(1.0, np.maximum(np.abs(low), np.abs(high)))
            values = actions.to_numpy()
            if ((values < low - slack) | (values > high + slack)).any():
                raise ProtocolError("action_range", "a squashed action outside the task's bounds")
