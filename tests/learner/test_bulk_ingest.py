"""TrajectoryBulk at the learner: the same counts, episodes, batches and replay as the chunks it carries, one
unit for the exactly-once and policy-lag rules, and refused by ChunkCheck where a chunk would be."""

from __future__ import annotations

from typing import Any

import msgspec
import numpy as np
import pytest
import torch

from pogrl.actor.core import ActorCore, ActorSettings, task_layout
from pogrl.learner.chunk_check import ChunkCheck
from pogrl.learner.core import LearnerCore
from pogrl.learner.episodes import WINDOW, EpisodeTracker
from pogrl.policy.acting import make_acting_policy
from pogrl.proto import NDArray, ProtocolError, TrajectoryBulk, TrajectoryChunk
from pogrl.proto.bulk import bulk_of, split
from pogrl.services.config.settings import RunConfig, build_config
from pogrl.services.roles.learner_service import build_chunk_check, build_core


def run_config(task: str, algo: str) -> RunConfig:
    return build_config(task=task, algo=algo, chunk_rows=16, envs_per_actor=4, steps=10**6)


def learner(config: RunConfig) -> LearnerCore:
    torch.manual_seed(0)
    run_task = config.make_task()
    return build_core(config, "learner", task_layout(run_task, config.policy_history_length), run_task)


def actor_messages(config: RunConfig, bulk: bool, steps: int = 150) -> list[Any]:
    """What the run's own actor sends in `steps` vector steps (its real policy and environments)."""
    policy = make_acting_policy(learner(config).weights(), seed=0)
    settings = ActorSettings(config.run_id, "actor-0", num_envs=config.envs_per_actor,
                             history_length=config.policy_history_length, chunk_rows=config.chunk_rows, seed=0)
    actor = ActorCore(config.make_task(), settings)
    actor.use_bulk(bulk)
    out: list[Any] = []
    for _ in range(steps):
        out += actor.step(policy, 0.5)
    actor.close()
    return out + actor.flush()


def check_of(config: RunConfig) -> ChunkCheck:
    run_task = config.make_task()
    return build_chunk_check(config, task_layout(run_task, config.policy_history_length), run_task)


def ledger(core: LearnerCore) -> dict[str, Any]:
    """The counts exactly; the returns (float sums, added in another order) to a relative 1e-9."""
    episodes = core.episodes
    return {"accepted": core.counters.accepted_samples, "completed": episodes.completed,
            "incomplete": episodes.incomplete, "steps": [(e.steps, e.partial_fraction) for e in episodes.window],
            "running": set(episodes._running),
            "returns": pytest.approx([x for e in episodes.window for x in (e.total, e.discounted)], rel=1e-9),
            "by_view": {v: pytest.approx(list(r), rel=1e-9) for v, r in episodes.by_view.items()}}


def same_ledger(a: LearnerCore, b: LearnerCore) -> None:
    left, right = ledger(a), ledger(b)
    for name in ("accepted", "completed", "incomplete", "steps", "running"):
        assert left[name] == right[name], name
    assert [x for e in a.episodes.window for x in (e.total, e.discounted)] == right["returns"]
    for view, returns in a.episodes.by_view.items():
        assert list(returns) == right["by_view"][view], view


@pytest.mark.parametrize(("task", "algo"), [("rocksample-4-4", "copos"), ("cartpole", "ppo")])
def test_on_policy_bulks_count_and_train_as_their_chunks(task: str, algo: str) -> None:
    config = run_config(task, algo)
    chunks, bulks = actor_messages(config, bulk=False), actor_messages(config, bulk=True)
    assert all(isinstance(b, TrajectoryBulk) for b in bulks)
    assert len(bulks) < len(chunks)
    by_chunk, by_bulk = learner(config), learner(config)
    check = check_of(config)
    for chunk in chunks:
        check.check(chunk, "actor-0")
        by_chunk.ingest(chunk)
    for bulk in bulks:
        check.check(bulk, "actor-0")
        by_bulk.ingest(bulk)
    same_ledger(by_bulk, by_chunk)
    assert by_bulk.counters.accepted_samples == 150 * config.envs_per_actor
    assert by_bulk.report().actors["actor-0"].accepted == by_chunk.report().actors["actor-0"].accepted == 600
    assert by_bulk.report().actors["actor-0"].seen_below == len(bulks)  # seqs number messages: one per bulk
    torch.manual_seed(1)
    chunk_metrics = by_chunk.update()  # type: ignore[attr-defined]
    torch.manual_seed(1)
    bulk_metrics = by_bulk.update()  # type: ignore[attr-defined]
    assert bulk_metrics["batch_samples"] == chunk_metrics["batch_samples"] == 600
    for (name, a), (_, b) in zip(by_chunk.policy_module()[0].state_dict().items(),
                                 by_bulk.policy_module()[0].state_dict().items(), strict=True):
        torch.testing.assert_close(a, b, msg=name)


def test_off_policy_bulks_fill_the_replay_as_their_chunks() -> None:
    config = run_config("gym:Pendulum-v1", "sac")
    by_chunk, by_bulk = learner(config), learner(config)
    for chunk in actor_messages(config, bulk=False, steps=80):
        by_chunk.ingest(chunk)
    for bulk in actor_messages(config, bulk=True, steps=80):
        by_bulk.ingest(bulk)
    assert by_bulk.counters.accepted_samples == by_chunk.counters.accepted_samples == 320
    assert by_chunk.replay is not None
    assert by_bulk.replay is not None
    assert len(by_bulk.replay) == len(by_chunk.replay)
    for name in ("rows", "acted", "rewards", "terminated", "is_step", "step", "segment"):
        np.testing.assert_array_equal(getattr(by_bulk.replay, name), getattr(by_chunk.replay, name), err_msg=name)
    assert (by_bulk.replay.written, by_bulk.replay.added) == (by_chunk.replay.written, by_chunk.replay.added)
    assert list(by_bulk.replay._segments) == list(by_chunk.replay._segments)


@pytest.mark.parametrize("capacity", [50, 100, 10_000])  # 100: the ring wraps inside a bulk; 50: a bulk over it
def test_a_replay_takes_a_bulk_as_its_chunks_one_by_one(capacity: int) -> None:
    from pogrl.learner.replay import ReplayBuffer

    config = run_config("gym:Pendulum-v1", "sac")
    layout = task_layout(config.make_task(), config.policy_history_length)
    by_chunk, by_bulk = ReplayBuffer(layout, capacity), ReplayBuffer(layout, capacity)
    for bulk in actor_messages(config, bulk=True, steps=60):
        by_bulk.add_bulk(bulk)
        for chunk in split(bulk):
            by_chunk.add_chunk(chunk)
    for name in ("rows", "acted", "rewards", "terminated", "is_step", "step", "segment"):
        np.testing.assert_array_equal(getattr(by_bulk, name), getattr(by_chunk, name), err_msg=name)
    assert (len(by_bulk), by_bulk.written, by_bulk.added) == (len(by_chunk), by_chunk.written, by_chunk.added)
    assert list(by_bulk._segments) == list(by_chunk._segments)


def _bulk(config: RunConfig) -> TrajectoryBulk:
    bulks = actor_messages(config, bulk=True, steps=40)
    return next(b for b in bulks if b.segments > 1)


def test_a_repeated_bulk_is_one_duplicate_and_counted_once() -> None:
    config = run_config("rocksample-4-4", "copos")
    core, bulk = learner(config), _bulk(config)
    core.ingest(bulk)
    with pytest.raises(ProtocolError) as info:
        core.ingest(bulk)
    assert info.value.reason == "duplicate"
    assert core.counters.duplicates == 1
    assert core.counters.accepted_samples == bulk.n_new


def test_a_bulk_over_the_policy_lag_is_dropped_whole() -> None:
    config = run_config("rocksample-4-4", "copos")
    core, bulk = learner(config), msgspec.structs.replace(_bulk(config), policy_version=3)
    with pytest.raises(ProtocolError) as info:
        core.ingest(bulk)
    assert info.value.reason == "policy_lag"
    assert core.counters.accepted_samples == 0
    assert core.counters.dropped["policy_lag"] == 1
    assert core.counters.dropped_samples["policy_lag"] == bulk.n_new


def test_a_bulk_arriving_with_the_batch_full_is_dropped_whole() -> None:
    config = build_config(task="rocksample-4-4", algo="copos", chunk_rows=16, envs_per_actor=4, steps=10**6,
                          copos={"batch_steps": 8})
    core = learner(config)
    first, second = actor_messages(config, bulk=True, steps=40)[:2]
    core.ingest(first)  # over the batch on its own: taken whole, as a chunk is
    assert core.counters.accepted_samples == first.n_new > 8
    with pytest.raises(ProtocolError) as info:
        core.ingest(second)
    assert info.value.reason == "not_accepting"
    assert core.counters.dropped_samples["not_accepting"] == second.n_new


def _replace_segments(bulk: TrajectoryBulk, **arrays: np.ndarray) -> TrajectoryBulk:
    return msgspec.structs.replace(bulk, **{name: NDArray.from_numpy(a) for name, a in arrays.items()})


def test_chunk_check_refuses_bulks_no_honest_actor_makes() -> None:
    config = run_config("rocksample-4-4", "copos")
    check, bulk = check_of(config), _bulk(config)
    check.check(bulk, "actor-0")

    def refused(forged: TrajectoryBulk, key: str = "actor-0") -> str:
        with pytest.raises(ProtocolError) as info:
            check.check(forged, key)
        return info.value.reason

    assert refused(bulk, key="actor-1") == "key"
    first = bulk.first_step.to_numpy().copy()
    first[0] += 1  # its context rows no longer what the history needs
    assert refused(_replace_segments(bulk, first_step=first)) == "episode"
    actions = bulk.actions.to_numpy().copy()
    actions[-1] = check.layout.action_dim
    assert refused(_replace_segments(bulk, actions=actions)) == "action_range"
    long = bulk_of(split(bulk) * (check.bulk_rows // bulk.n_rows + 1), seq=bulk.seq)
    assert long.n_rows > check.bulk_rows
    assert refused(long) == "episode"


def test_a_segment_longer_than_chunk_rows_is_refused() -> None:
    config = run_config("rocksample-4-4", "copos")
    strict = ChunkCheck(check_of(config).layout, chunk_rows=2, context_rows=4, envs=4)
    bulk = _bulk(config)
    assert (np.diff(bulk.offsets.to_numpy()) - bulk.n_context.to_numpy()).max() > 2
    with pytest.raises(ProtocolError) as info:
        strict.check(bulk)
    assert info.value.reason == "episode"


def _whole(episode: int, rewards: list[float], partial: bool, actor: str = "a") -> TrajectoryChunk:
    """A whole episode of len(rewards) steps, every step acted on the partial view or none."""
    n = len(rewards)
    terminated = np.zeros(n, bool)
    terminated[-1] = True
    obs = NDArray.from_numpy(np.zeros((n + 1, 2), np.float32))
    return TrajectoryChunk(
        v=1, run_id="run", actor_id=actor, env_index=0, episode_id=episode, seq=0, policy_version=0, first_step=0,
        n_context=0, full_obs=obs, partial_obs=obs, acted_partial=NDArray.from_numpy(np.full(n + 1, partial)),
        actions=NDArray.from_numpy(np.zeros(n, np.int64)), log_probs=NDArray.from_numpy(np.zeros(n, np.float32)),
        rewards=NDArray.from_numpy(np.asarray(rewards, np.float32)), terminated=NDArray.from_numpy(terminated),
        truncated=NDArray.from_numpy(np.zeros(n, bool)))


def test_episode_windows_of_a_bulk_are_those_of_its_chunks_in_order() -> None:
    """More than WINDOW whole episodes of each view in one bulk, a continuation, and a forged repeat of an
    episode id that is running: the windows and counts come out as chunk by chunk."""
    rng = np.random.default_rng(0)
    pieces = [_whole(e, rng.normal(size=int(rng.integers(1, 6))).tolist(), partial=bool(e % 3)) for e in range(150)]
    opening = msgspec.structs.replace(_whole(900, [1.0, 2.0], partial=False), terminated=NDArray.from_numpy(
        np.zeros(2, bool)))  # an episode left open
    repeat = _whole(900, [5.0], partial=True)  # a whole "episode" whose id is running: not whole, as add finds
    mixed = [*pieces[:70], opening, *pieces[70:], repeat]
    by_chunk, by_bulk = EpisodeTracker(discount=0.9), EpisodeTracker(discount=0.9)
    for chunk in mixed:
        by_chunk.add(chunk)
    by_bulk.add_bulk(bulk_of(mixed, seq=0))
    assert (by_bulk.completed, by_bulk.incomplete) == (by_chunk.completed, by_chunk.incomplete) == (150, 1)
    assert len(by_bulk.window) == WINDOW
    assert [e.steps for e in by_bulk.window] == [e.steps for e in by_chunk.window]
    assert [e.total for e in by_bulk.window] == pytest.approx([e.total for e in by_chunk.window])
    assert [e.discounted for e in by_bulk.window] == pytest.approx([e.discounted for e in by_chunk.window])
    for view in by_chunk.by_view:
        assert list(by_bulk.by_view[view]) == pytest.approx(list(by_chunk.by_view[view])), view
    assert by_bulk._running.keys() == by_chunk._running.keys() == set()
