"""A replay buffer that keeps both views of every step and builds histories when it samples.

Design. The buffer is a preallocated numpy ring of *rows*, not of histories. A row is one step of
one episode: `[full view | partial view | previous action]` in one float32 array (the previous
action encoded as in the history, zeros on an episode's first step), plus the view the actor acted
on (flag), the reward and termination of the step taken there, its step index in the episode, the
policy version that acted it (the learner's staleness metrics read it), and the ring position
where its chunk's segment starts. `add_chunk` writes a chunk as one contiguous segment: the
context rows its new rows' histories read (`min(length - 1, first_step)` of the chunk's leading
rows; the chunk must carry `min(length, first_step)` so that the oldest kept row has its previous
action), the new rows, and the bootstrap row (the observation after the last
step). A transition is a new row t: its history is rows t, t-1, ..., t-L+1 of its segment, its next
history rows t+1, ..., t-L+2 (t+1 is the bootstrap row after the last step), and its action is row
t+1's previous action. Frames before the episode's start are zeros, exactly as `HistoryLayout.build`
makes them. Sampling is vectorised index arithmetic: one gather of `length + 1` rows per sample
serves both histories and the action, and the view is chosen per frame at that moment, so one
stored step can be served in any view ("insert", "sample", "full", "partial", and a second view
for an asymmetric critic) at no extra storage.

Why rows and not histories: four stored histories per step (full and partial, at t and t+1) cost
`4 * input_dim` floats, 960 bytes per step for Hopper with 4 frames (input_dim 60), 480 MB at the
paper's 500k; a row slot costs `4 * (2 * obs_dim + action_dim + 3) + 11` bytes (Hopper: 123 bytes,
61.5 MB at 500k slots) and does not grow with the history length. The prices: (a) each segment's
context and bootstrap rows, `(min(length - 1, first_step) + 1) / n_new` extra slots per step (about
6% with the actor's default 64-row chunks and 4 frames; much more for tiny chunks, e.g. when new
weights reach the actor every few steps), so `capacity` counts row slots and `len()` the
transitions held; (b) building histories at sample time: about 0.5 ms for a batch of 256 Hopper
histories on a loaded 2-core machine (benchmarks/bench_sac_update.py prints it), against tens of
milliseconds for the 2x256 SAC update that consumes the batch.

Overwriting: the ring overwrites the oldest slots; a transition is valid while its whole segment
(context, new rows, bootstrap row) is unoverwritten, i.e. while its segment start is within the
last `capacity` slots written. Partly overwritten segments stop being sampled at once. Sampling is
uniform over the valid transitions (rejection over slots; stored context/bootstrap rows and stale
slots are redrawn).

Views (`mode` of `sample`):
- "insert": the paper's replay mixing. Every frame is in the view the actor acted on, recorded in
  the chunk (drawn with the p_partial current when the step was taken), so a sample's view is
  fixed when it enters the buffer. The paper warns that a long buffer keeps serving full samples
  after the mixing phase ends.
- "sample": the view is redrawn for each sampled transition with the current `p_partial`; all
  frames of its history and next history are in that view, with the flags set accordingly, so no
  full sample outlives the mixing phase, whatever the buffer length.
- "full" / "partial": a fixed view (an asymmetric critic's input, or the baselines).
"""

from __future__ import annotations

from collections import deque
from typing import Any, NamedTuple

import numpy as np
import torch

from pogrl.learner.replay_modes import REPLAY_MODES, ReplayMode
from pogrl.policy.history import HistoryLayout
from pogrl.proto import TrajectoryBulk, TrajectoryChunk
from pogrl.proto.bulk import split


class ReplayBatch(NamedTuple):
    inputs: torch.Tensor  # [n, input_dim] float32: histories at t in the sampled view
    actions: torch.Tensor  # [n, action_dim] float32 (continuous) or [n] int64 (discrete)
    rewards: torch.Tensor  # [n] float32
    next_inputs: torch.Tensor  # [n, input_dim] float32: histories at t+1 (the bootstrap row after the last step)
    terminated: torch.Tensor  # [n] float32: 1.0 where the step terminated the episode (truncated: 0.0)
    partial: torch.Tensor  # [n] bool: the newest frame of `inputs` is partial
    critic_inputs: torch.Tensor  # [n, input_dim]: the critic's view at t (`inputs` itself unless asked otherwise)
    critic_next_inputs: torch.Tensor  # [n, input_dim]: the critic's view at t+1 (`next_inputs` unless asked)

    def __len__(self) -> int:
        return len(self.rewards)


_ARRAYS = ("rows", "acted", "rewards", "terminated", "is_step", "step", "segment", "version")


class ReplayBuffer:
    """Ring of `capacity` row slots; see the module docstring for the design."""

    def __init__(self, layout: HistoryLayout, capacity: int = 500_000) -> None:
        if capacity < 2:
            raise ValueError(f"capacity must be at least 2, got {capacity}")
        self.layout = layout
        self.capacity = capacity
        d, a = layout.obs_dim, layout.action_dim
        # per slot [full view | partial view | previous action (encoded, zeros on an episode's first step)]:
        # a frame's content in either view comes from one gather
        self.rows = np.zeros((capacity, 2 * d + a), np.float32)
        self.acted = np.zeros(capacity, bool)  # the actor acted on the partial view
        self.rewards = np.zeros(capacity, np.float32)  # of the step taken at this row
        self.terminated = np.zeros(capacity, bool)
        self.is_step = np.zeros(capacity, bool)  # a new row of its chunk: a transition (not context, not bootstrap)
        self.step = np.zeros(capacity, np.int32)  # step index within the episode
        self.segment = np.full(capacity, -1, np.int64)  # absolute write position of the row's segment start
        self.version = np.zeros(capacity, np.int32)  # policy version that acted the row's chunk
        self.sampled_versions = np.zeros(0, np.int32)  # policy versions of the last `sample`'s transitions
        self.written = 0  # row slots written, over the buffer's life (absolute position of the next row)
        self.added = 0  # transitions added, over the buffer's life
        self._segments: deque[tuple[int, int]] = deque()  # (segment start, transitions) of live segments
        self._live = 0  # valid transitions held
        self._offsets = np.arange(-1, layout.length, dtype=np.int64)  # frame k of the L+1 gathered rows: t+1-k

    def __len__(self) -> int:
        return self._live

    @property
    def nbytes(self) -> int:
        return sum(getattr(self, name).nbytes for name in _ARRAYS)

    def add_chunk(self, chunk: TrajectoryChunk) -> None:
        """Store the chunk's new rows (rows n_context..), the context rows they read and the bootstrap row.

        The history of the first new row (step f) reads rows f-L+1..f and the action of row f-L (the
        previous action of row f-L+1), so the chunk must carry min(L, f) context rows; the buffer keeps
        min(L-1, f) of them, each with its previous action.
        """
        length = self.layout.length
        if chunk.n_context < min(length, chunk.first_step):
            raise ValueError(
                f"chunk has {chunk.n_context} context rows at step {chunk.first_step}; "
                f"histories of {length} frames need {min(length, chunk.first_step)}"
            )
        keep = min(length - 1, chunk.first_step)  # context rows kept
        first = chunk.n_context - keep  # first chunk row kept; its previous action is row first-1's
        m = chunk.n_rows + 1 - first  # segment: context, new rows, bootstrap row
        if m > self.capacity:
            raise ValueError(f"a chunk of {m} rows does not fit a buffer of {self.capacity} slots")
        d = self.layout.obs_dim
        slots = (self.written + np.arange(m)) % self.capacity
        body = slots[:-1]
        actions = self.layout.encode_actions(chunk.actions.to_numpy())
        self.rows[slots, :d] = chunk.full_obs.to_numpy()[first:]
        self.rows[slots, d : 2 * d] = chunk.partial_obs.to_numpy()[first:]
        self.rows[slots[1:], 2 * d :] = actions[first:]
        self.rows[slots[0], 2 * d :] = actions[first - 1] if first > 0 else 0.0  # first == 0: episode step 0
        self.acted[slots] = chunk.acted_partial.to_numpy()[first:]
        self.rewards[body] = chunk.rewards.to_numpy()[first:]
        self.terminated[body] = chunk.terminated.to_numpy()[first:]
        last = slots[-1]
        self.rewards[last], self.terminated[last] = 0.0, False
        self.is_step[slots] = False
        self.is_step[body[keep:]] = True
        self.step[slots] = chunk.first_step - keep + np.arange(m)
        self.segment[slots] = self.written
        self.version[slots] = chunk.policy_version
        self._segments.append((self.written, chunk.n_new))
        self._live += chunk.n_new
        self.written += m
        self.added += chunk.n_new
        self._expire()

    def add_bulk(self, bulk: TrajectoryBulk) -> None:
        """`add_chunk` of every segment of a bulk, in order, in one pass per array (a bulk longer than the
        buffer, whose later segments overwrite its earlier ones, goes segment by segment)."""
        length, d = self.layout.length, self.layout.obs_dim
        offsets, context, first_step = bulk.offsets.to_numpy(), bulk.n_context.to_numpy(), bulk.first_step.to_numpy()
        if (context < np.minimum(length, first_step)).any():
            raise ValueError(f"a segment has fewer context rows than histories of {length} frames need")
        rows = np.diff(offsets)
        keep = np.minimum(length - 1, first_step)  # context rows kept
        first = context - keep  # first segment row kept
        m = rows + 1 - first  # slots of each segment: kept context, new rows, bootstrap row
        if m.sum() > self.capacity:
            for chunk in split(bulk):
                self.add_chunk(chunk)
            return
        starts = self.written + np.cumsum(m) - m  # absolute position of each segment's first slot
        i = np.arange(int(m.sum())) - np.repeat(starts - self.written, m)  # slot index within its segment
        seg = np.repeat(np.arange(len(m)), m)
        slots = (np.repeat(starts, m) + i) % self.capacity
        row = offsets[seg] + first[seg] + i  # the segment row of each slot (rows[seg] itself: the bootstrap)
        bootstrap = i == m[seg] - 1
        obs_row = row + seg  # each segment's observation rows include the bootstraps before it
        actions = self.layout.encode_actions(bulk.actions.to_numpy())
        self.rows[slots, :d] = bulk.full_obs.to_numpy()[obs_row]
        self.rows[slots, d : 2 * d] = bulk.partial_obs.to_numpy()[obs_row]
        has_prev = (first[seg] + i) > 0  # the previous action exists within the segment (else: step 0, zeros)
        self.rows[slots, 2 * d :] = np.where(has_prev[:, None], actions[np.maximum(row - 1, 0)], 0.0)
        self.acted[slots] = bulk.acted_partial.to_numpy()[obs_row]
        body = np.minimum(row, bulk.n_rows - 1)  # bootstrap slots read a valid row, then are zeroed
        self.rewards[slots] = np.where(bootstrap, 0.0, bulk.rewards.to_numpy()[body])
        self.terminated[slots] = ~bootstrap & bulk.terminated.to_numpy()[body]
        self.is_step[slots] = (i >= keep[seg]) & ~bootstrap
        self.step[slots] = first_step[seg] - keep[seg] + i
        self.segment[slots] = np.repeat(starts, m)
        self.version[slots] = bulk.policy_version
        new = rows - context
        self._segments.extend(zip(starts.tolist(), new.tolist(), strict=True))
        self._live += int(new.sum())
        self.written += int(m.sum())
        self.added += int(new.sum())
        self._expire()

    def _expire(self) -> None:
        oldest = self.written - self.capacity
        while self._segments and self._segments[0][0] < oldest:
            self._live -= self._segments.popleft()[1]

    def sample(
        self,
        batch_size: int,
        rng: np.random.Generator,
        p_partial: float = 0.0,
        mode: ReplayMode = "insert",
        critic_mode: ReplayMode | None = None,
    ) -> ReplayBatch:
        """A uniform batch of transitions in the view `mode` chooses (see the module docstring).

        `critic_mode` builds the critic's histories of the same transitions in a second view (e.g.
        "full" for an asymmetric critic; "sample" would draw its own views); None: the critic sees
        `inputs` / `next_inputs` (the same tensors). Both histories of a transition, at t and t+1, are
        always in the same view.
        """
        if mode not in REPLAY_MODES or (critic_mode is not None and critic_mode not in REPLAY_MODES):
            raise ValueError(f"replay mode must be one of {REPLAY_MODES}, got {mode!r} / {critic_mode!r}")
        if self._live == 0:
            raise ValueError("the replay buffer holds no transitions")
        slots = self._draw(batch_size, rng)
        self.sampled_versions = self.version[slots]
        pos = (slots[:, None] - self._offsets) % self.capacity  # [b, L+1]: rows t+1, t, t-1, ..., t-L+1
        exists = (self.step[slots][:, None] >= self._offsets)[..., None]  # frames before the episode start: zeros
        rows = self.rows[pos]  # [b, L+1, 2d+a]
        inputs, next_inputs, flags = self._histories(rows, pos, exists, mode, p_partial, rng)
        critic_inputs, critic_next = inputs, next_inputs
        if critic_mode is not None:
            critic_inputs, critic_next, _ = self._histories(rows, pos, exists, critic_mode, p_partial, rng)
        actions = rows[:, 0, 2 * self.layout.obs_dim :]  # the step's action: row t+1's previous action
        return ReplayBatch(
            inputs=inputs,
            actions=torch.from_numpy(actions.argmax(1) if self.layout.discrete else actions.copy()),
            rewards=torch.from_numpy(self.rewards[slots]),
            next_inputs=next_inputs,
            terminated=torch.from_numpy(self.terminated[slots].astype(np.float32)),
            partial=torch.from_numpy(flags[:, 1].copy()),
            critic_inputs=critic_inputs,
            critic_next_inputs=critic_next,
        )

    def _draw(self, batch_size: int, rng: np.random.Generator) -> np.ndarray:
        """Slots of `batch_size` valid transitions, uniform: rejection over the written slots."""
        high = min(self.written, self.capacity)
        oldest = self.written - self.capacity
        got: list[np.ndarray] = []
        have = 0
        while have < batch_size:
            cand = rng.integers(0, high, size=2 * batch_size)
            cand = cand[self.is_step[cand] & (self.segment[cand] >= oldest)]
            got.append(cand)
            have += len(cand)
        return np.concatenate(got)[:batch_size]

    def _histories(
        self,
        rows: np.ndarray,
        pos: np.ndarray,
        exists: np.ndarray,
        mode: ReplayMode,
        p_partial: float,
        rng: np.random.Generator,
    ) -> tuple[torch.Tensor, torch.Tensor, np.ndarray]:
        """(histories at t, at t+1, frame flags [b, L+1]) of the gathered rows in one view."""
        b, frames, _ = rows.shape
        d = self.layout.obs_dim
        if mode == "insert":
            flags = self.acted[pos]
        elif mode == "sample":
            flags = np.repeat(rng.random((b, 1)) < p_partial, frames, axis=1)
        else:
            flags = np.full((b, frames), mode == "partial")
        out = np.empty((b, frames, self.layout.frame_dim), np.float32)
        out[..., 0] = flags
        if mode == "full":
            out[..., 1 : 1 + d] = rows[..., :d]
        elif mode == "partial":
            out[..., 1 : 1 + d] = rows[..., d : 2 * d]
        else:
            np.copyto(out[..., 1 : 1 + d], np.where(flags[..., None], rows[..., d : 2 * d], rows[..., :d]))
        out[..., 1 + d :] = rows[..., 2 * d :]
        out *= exists
        size = self.layout.input_dim
        inputs = torch.from_numpy(out[:, 1:].reshape(b, size))
        next_inputs = torch.from_numpy(out[:, :-1].reshape(b, size))
        return inputs, next_inputs, flags

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume (the written slots as tensors, counters, the layout): plain data only,
        so that the replay file loads with weights_only=True."""
        high = min(self.written, self.capacity)
        layout = self.layout
        state: dict[str, Any] = {
            "capacity": self.capacity,
            "layout": (layout.obs_dim, layout.action_dim, layout.discrete, layout.length),
            "written": self.written,
            "added": self.added,
        }
        state.update({name: torch.from_numpy(getattr(self, name)[:high].copy()) for name in _ARRAYS})
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        layout = self.layout
        if state["capacity"] != self.capacity or tuple(state["layout"]) != (
            layout.obs_dim, layout.action_dim, layout.discrete, layout.length
        ):
            raise ValueError(
                f"replay state of capacity {state['capacity']} and layout {state['layout']} does not fit "
                f"capacity {self.capacity} and {layout}"
            )
        self.written, self.added = int(state["written"]), int(state["added"])
        high = min(self.written, self.capacity)
        for name in _ARRAYS:
            array = getattr(self, name)
            saved = state.get(name, 0)  # a replay saved before versions were kept: version 0
            array[:high] = saved.numpy() if isinstance(saved, torch.Tensor) else saved
            array[high:] = -1 if name == "segment" else 0
        oldest = self.written - self.capacity
        live = self.is_step & (self.segment >= oldest)
        starts, counts = np.unique(self.segment[live], return_counts=True)
        order = np.argsort(starts)
        self._segments = deque((int(s), int(c)) for s, c in zip(starts[order], counts[order], strict=True))
        self._live = int(counts.sum())
