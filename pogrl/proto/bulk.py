"""TrajectoryBulk to and from TrajectoryChunks: the same rows, one message or one per segment."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pogrl.proto.arrays import NDArray
from pogrl.proto.messages import TrajectoryBulk, TrajectoryChunk
from pogrl.proto.unchecked import unchecked_array, unchecked_chunk
from pogrl.proto.version import PROTOCOL_MAJOR

_PER_ROW = ("actions", "log_probs", "rewards", "terminated", "truncated")
_PER_OBS = ("full_obs", "partial_obs", "acted_partial")


def bulk_of(chunks: Sequence[TrajectoryChunk], seq: int) -> TrajectoryBulk:
    """The chunks (of one actor and one policy version) as one bulk numbered `seq`; checked as it is built."""
    if not chunks:
        raise ValueError("a bulk needs at least one chunk")
    first = chunks[0]
    if any(c.actor_id != first.actor_id or c.policy_version != first.policy_version for c in chunks):
        raise ValueError("a bulk holds the chunks of one actor and one policy version")
    counts = np.array([c.n_rows for c in chunks], np.int64)
    states = [c.policy_state for c in chunks]
    fields = {name: NDArray.from_numpy(np.concatenate([getattr(c, name).to_numpy() for c in chunks]))
              for name in (*_PER_ROW, *_PER_OBS)}
    return TrajectoryBulk(
        v=PROTOCOL_MAJOR, run_id=first.run_id, actor_id=first.actor_id, seq=seq, policy_version=first.policy_version,
        env_index=_ints([c.env_index for c in chunks]), episode_id=_ints([c.episode_id for c in chunks]),
        first_step=_ints([c.first_step for c in chunks]), n_context=_ints([c.n_context for c in chunks]),
        offsets=NDArray.from_numpy(np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)),
        policy_state=None if states[0] is None else NDArray.from_numpy(
            np.stack([s.to_numpy() for s in states if s is not None])),
        **fields,
    )


def _ints(values: list[int]) -> NDArray:
    return NDArray.from_numpy(np.asarray(values, np.int64))


def split(bulk: TrajectoryBulk, seq: int | None = None) -> list[TrajectoryChunk]:
    """The bulk's segments as chunks (its checks held for every segment, so they are built unchecked);
    numbered `seq`, `seq + 1`, ... (default: every one the bulk's own seq)."""
    offsets = bulk.offsets.to_numpy()
    per_row = {name: getattr(bulk, name).to_numpy() for name in _PER_ROW}
    per_obs = {name: getattr(bulk, name).to_numpy() for name in _PER_OBS}
    states = None if bulk.policy_state is None else bulk.policy_state.to_numpy()
    env, episode = bulk.env_index.to_numpy().tolist(), bulk.episode_id.to_numpy().tolist()
    first, context = bulk.first_step.to_numpy().tolist(), bulk.n_context.to_numpy().tolist()
    chunks = []
    for j, (start, end) in enumerate(zip(offsets[:-1].tolist(), offsets[1:].tolist(), strict=True)):
        chunks.append(unchecked_chunk(
            v=bulk.v, run_id=bulk.run_id, actor_id=bulk.actor_id, env_index=env[j], episode_id=episode[j],
            seq=bulk.seq if seq is None else seq + j, policy_version=bulk.policy_version, first_step=first[j],
            n_context=context[j], policy_state=None if states is None else unchecked_array(states[j]),
            **{name: unchecked_array(values[start:end]) for name, values in per_row.items()},
            **{name: unchecked_array(values[start + j : end + j + 1]) for name, values in per_obs.items()},
        ))
    return chunks
