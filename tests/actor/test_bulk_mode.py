"""The actor core in bulk mode: the same rows as chunk mode, cut into TrajectoryBulk messages."""

from __future__ import annotations

import msgspec
import pytest
import torch

from pogrl.actor.core import ActorCore, ActorSettings
from pogrl.actor.tasks import make_task
from pogrl.learner.ppo import ActorCritic, PPOConfig
from pogrl.policy.acting import make_acting_policy
from pogrl.policy.networks import tensors_from_module
from pogrl.proto import PROTOCOL_MAJOR, PolicyWeights, TrajectoryBulk, TrajectoryChunk, encode
from pogrl.proto.bulk import split

Message = TrajectoryChunk | TrajectoryBulk


def make_actor(task: str, bulk: bool, envs: int = 6, chunk_rows: int = 5, bulk_rows: int = 40) -> ActorCore:
    settings = ActorSettings("run", "actor-0", num_envs=envs, history_length=3, chunk_rows=chunk_rows, seed=1,
                             id_base=100, bulk_rows=bulk_rows)
    actor = ActorCore(make_task(task), settings)
    assert actor.use_bulk(bulk) == []
    return actor


def weights(actor: ActorCore, version: int = 0) -> PolicyWeights:
    torch.manual_seed(0)
    model = ActorCritic(actor.layout, PPOConfig())
    return PolicyWeights(v=PROTOCOL_MAJOR, run_id="run", version=version, iteration=0, spec=model.spec,
                         tensors=tensors_from_module(model.policy))


def run(actor: ActorCore, steps: int, new_version_at: int | None = None) -> list[Message]:
    first = make_acting_policy(weights(actor), seed=0)
    second = make_acting_policy(weights(actor, version=1), seed=0)
    out: list[Message] = []
    for step in range(steps):
        policy = second if new_version_at is not None and step >= new_version_at else first
        out += actor.step(policy, 0.5)
    return out + actor.flush()


def as_chunks(messages: list[Message]) -> list[TrajectoryChunk]:
    return [c for m in messages for c in (split(m) if isinstance(m, TrajectoryBulk) else [m])]


def by_piece(chunks: list[TrajectoryChunk]) -> dict[tuple[int, int, int], bytes]:
    """Chunk bytes (seq aside: a bulk numbers messages, not chunks) by (environment, episode, first step)."""
    return {(c.env_index, c.episode_id, c.first_step): encode(msgspec.structs.replace(c, seq=0)) for c in chunks}


@pytest.mark.parametrize("task", ["rocksample-4-4", "cartpole"])
def test_bulks_carry_exactly_the_chunks_of_chunk_mode(task: str) -> None:
    chunked = run(make_actor(task, bulk=False), 120, new_version_at=70)
    bulked = run(make_actor(task, bulk=True), 120, new_version_at=70)
    assert all(isinstance(m, TrajectoryChunk) for m in chunked)
    assert all(isinstance(m, TrajectoryBulk) for m in bulked)
    assert len(bulked) < len(chunked)
    assert by_piece(as_chunks(bulked)) == by_piece(chunked)
    assert len(as_chunks(bulked)) == len(chunked)
    assert sum(m.n_new for m in bulked) == sum(m.n_new for m in chunked) == 6 * 120
    assert {m.policy_version for m in bulked} == {0, 1}


def test_a_bulk_is_cut_once_its_rows_reach_bulk_rows_and_numbered_in_order() -> None:
    actor = make_actor("rocksample-4-4", bulk=True, bulk_rows=40)
    policy = make_acting_policy(weights(actor), seed=0)
    bulks: list[Message] = []
    held_before: list[int] = []
    for _ in range(200):
        held_before.append(sum(s.n_rows for s in actor.adder.taken))
        bulks += actor.step(policy, 0.5)
        assert sum(s.n_rows for s in actor.adder.taken) < 40  # nothing at or over the cut is held back
    assert bulks, "200 steps of 6 boards fill a 40-row bulk"
    assert [m.seq for m in bulks] == list(range(100, 100 + len(bulks)))
    assert all(m.n_rows >= 40 for m in bulks)


def test_turning_bulk_mode_off_sends_what_it_held_as_numbered_chunks() -> None:
    actor = make_actor("rocksample-4-4", bulk=True, bulk_rows=10_000)  # never cut by size
    policy = make_acting_policy(weights(actor), seed=0)
    for _ in range(30):
        assert actor.step(policy, 0.5) == []
    held = actor.use_bulk(False)
    assert held
    assert all(isinstance(c, TrajectoryChunk) for c in held)
    assert [c.seq for c in held] == list(range(100, 100 + len(held)))
    after = actor.step(policy, 0.5) + actor.flush()
    assert after
    assert all(isinstance(c, TrajectoryChunk) for c in after)
    assert min(c.seq for c in after) == 100 + len(held)
    assert actor.use_bulk(False) == []
