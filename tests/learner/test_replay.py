"""The replay buffer against HistoryLayout.build over whole episodes, in every view."""

from __future__ import annotations

from dataclasses import dataclass

import msgspec
import numpy as np
import pytest
import torch

from pogrl.learner.replay import ReplayBuffer
from pogrl.policy.history import HistoryLayout
from pogrl.proto import TrajectoryChunk
from tests.one_env_adder import OneEnvAdder

LAYOUT = HistoryLayout(obs_dim=3, action_dim=2, discrete=False, length=3)
MASKED = 1  # the partial view zeroes this dimension


@dataclass
class Episode:
    full: np.ndarray  # [T+1, d]
    partial: np.ndarray
    acted: np.ndarray  # [T+1]
    actions: np.ndarray  # [T, a]
    terminated: bool


def make_episodes(
    lengths: list[int], chunk_rows: int = 4, seed: int = 0, p_partial: float = 0.5, context: int = LAYOUT.length
) -> tuple[list[Episode], list[TrajectoryChunk]]:
    """Random episodes through the real adder; reward = 1000 * episode + step identifies a transition."""
    rng = np.random.default_rng(seed)
    episodes, chunks = [], []
    adder = OneEnvAdder("run", "actor-0", context, chunk_rows)
    for e, length in enumerate(lengths):
        full = rng.normal(size=(length + 1, LAYOUT.obs_dim)).astype(np.float32)
        partial = full.copy()
        partial[:, MASKED] = 0.0
        acted = rng.random(length + 1) < p_partial
        actions = rng.uniform(-1, 1, size=(length, LAYOUT.action_dim)).astype(np.float32)
        terminated = e % 2 == 0
        adder.start(e, full[0], partial[0], bool(acted[0]))
        for t in range(length):
            end = t == length - 1
            chunk = adder.add(actions[t], 0.0, 1000.0 * e + t, end and terminated, end and not terminated,
                              full[t + 1], partial[t + 1], bool(acted[t + 1]), 0, len(chunks))
            if chunk is not None:
                chunks.append(chunk)
        episodes.append(Episode(full, partial, acted, actions, terminated))
    return episodes, chunks


def expected(episode: Episode, view: str) -> np.ndarray:
    """[T+1, input_dim] histories of the whole episode in a view."""
    if view == "full":
        obs, flags = episode.full, np.zeros(len(episode.full), bool)
    elif view == "partial":
        obs, flags = episode.partial, np.ones(len(episode.full), bool)
    else:
        obs, flags = np.where(episode.acted[:, None], episode.partial, episode.full), episode.acted
    return LAYOUT.build(obs, flags, episode.actions, 0)


def ids(rewards: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    r = rewards.numpy().astype(np.int64)
    return r // 1000, r % 1000


def filled(lengths: list[int], capacity: int = 10_000, **kwargs: float) -> tuple[list[Episode], ReplayBuffer]:
    episodes, chunks = make_episodes(lengths, **kwargs)  # type: ignore[arg-type]
    buffer = ReplayBuffer(LAYOUT, capacity)
    for chunk in chunks:
        buffer.add_chunk(chunk)
    return episodes, buffer


LENGTHS = [10, 1, 2, 7, 3, 13]


@pytest.mark.parametrize(("mode", "context"), [("insert", 3), ("full", 3), ("partial", 3), ("insert", 5)])
def test_round_trip_matches_build_over_the_whole_episode(mode: str, context: int) -> None:
    episodes, chunks = make_episodes(LENGTHS, context=context)  # 3: exactly the history length, 5: more
    assert any(c.n_context > 0 for c in chunks), "some chunk must continue an episode cut mid-way"
    buffer = ReplayBuffer(LAYOUT, 10_000)
    for chunk in chunks:
        buffer.add_chunk(chunk)
    assert len(buffer) == buffer.added == sum(LENGTHS)
    batch = buffer.sample(400, np.random.default_rng(1), mode=mode)  # type: ignore[arg-type]
    episode_ids, steps = ids(batch.rewards)
    assert len({(e, t) for e, t in zip(episode_ids, steps, strict=True)}) == sum(LENGTHS)  # every one drawn
    for i, (e, t) in enumerate(zip(episode_ids, steps, strict=True)):
        episode = episodes[e]
        histories = expected(episode, mode)
        np.testing.assert_array_equal(batch.inputs[i].numpy(), histories[t])
        np.testing.assert_array_equal(batch.next_inputs[i].numpy(), histories[t + 1])
        np.testing.assert_array_equal(batch.actions[i].numpy(), episode.actions[t])
        last = t == len(episode.actions) - 1
        assert batch.terminated[i].item() == float(last and episode.terminated)
        assert batch.partial[i].item() == bool(histories[t][0])
    assert batch.critic_inputs is batch.inputs
    assert batch.critic_next_inputs is batch.next_inputs


def test_insert_reproduces_the_actors_acted_flags() -> None:
    episodes, buffer = filled(LENGTHS)
    batch = buffer.sample(300, np.random.default_rng(2), p_partial=1.0, mode="insert")  # p_partial is ignored
    episode_ids, steps = ids(batch.rewards)
    acted = np.array([episodes[e].acted[t] for e, t in zip(episode_ids, steps, strict=True)])
    np.testing.assert_array_equal(batch.partial.numpy(), acted)
    np.testing.assert_array_equal(batch.inputs[:, 0].numpy(), acted.astype(np.float32))
    assert 0 < acted.mean() < 1


@pytest.mark.parametrize("p_partial", [0.0, 1.0])
def test_sample_mode_redraws_every_frame(p_partial: float) -> None:
    episodes, buffer = filled(LENGTHS)
    batch = buffer.sample(200, np.random.default_rng(3), p_partial=p_partial, mode="sample")
    view = "partial" if p_partial == 1.0 else "full"
    assert (batch.partial.numpy() == bool(p_partial)).all()
    assert (batch.inputs[:, 0].numpy() == p_partial).all()  # the newest frame's flag
    if p_partial == 1.0:
        assert (batch.inputs[:, 1 + MASKED].numpy() == 0).all()  # partial dims are zero
    for i, (e, t) in enumerate(zip(*ids(batch.rewards), strict=True)):
        histories = expected(episodes[e], view)  # every frame, current and next, in that view
        np.testing.assert_array_equal(batch.inputs[i].numpy(), histories[t])
        np.testing.assert_array_equal(batch.next_inputs[i].numpy(), histories[t + 1])


def test_sample_mode_mixes_whole_samples_at_p_partial() -> None:
    episodes, buffer = filled(LENGTHS, p_partial=0.0)  # the actor acted on full views only
    batch = buffer.sample(4000, np.random.default_rng(4), p_partial=0.3, mode="sample")
    assert abs(batch.partial.float().mean().item() - 0.3) < 0.03
    for i, (e, t) in enumerate(zip(*ids(batch.rewards), strict=True)):
        view = "partial" if batch.partial[i] else "full"
        histories = expected(episodes[e], view)
        np.testing.assert_array_equal(batch.inputs[i].numpy(), histories[t])
        np.testing.assert_array_equal(batch.next_inputs[i].numpy(), histories[t + 1])


def test_asymmetric_critic_gets_full_histories_of_the_same_transitions() -> None:
    episodes, buffer = filled(LENGTHS)
    batch = buffer.sample(200, np.random.default_rng(5), p_partial=1.0, mode="sample", critic_mode="full")
    for i, (e, t) in enumerate(zip(*ids(batch.rewards), strict=True)):
        np.testing.assert_array_equal(batch.inputs[i].numpy(), expected(episodes[e], "partial")[t])
        np.testing.assert_array_equal(batch.critic_inputs[i].numpy(), expected(episodes[e], "full")[t])
        np.testing.assert_array_equal(batch.critic_next_inputs[i].numpy(), expected(episodes[e], "full")[t + 1])


def test_truncated_step_bootstraps_from_the_bootstrap_row() -> None:
    episodes, buffer = filled([5, 6])  # episode 0 terminates, episode 1 is truncated
    batch = buffer.sample(300, np.random.default_rng(6), mode="full")
    episode_ids, steps = ids(batch.rewards)
    last_truncated = (episode_ids == 1) & (steps == 5)
    last_terminated = (episode_ids == 0) & (steps == 4)
    assert last_truncated.any()
    assert last_terminated.any()
    assert (batch.terminated.numpy()[last_truncated] == 0).all()
    assert (batch.terminated.numpy()[last_terminated] == 1).all()
    bootstrap = expected(episodes[1], "full")[6]  # the observation after the last step
    np.testing.assert_array_equal(batch.next_inputs[np.flatnonzero(last_truncated)[0]].numpy(), bootstrap)
    assert batch.terminated.sum().item() == last_terminated.sum()


def test_ring_wraps_and_overwrites_the_oldest() -> None:
    lengths = [9] * 12
    episodes, chunks = make_episodes(lengths, chunk_rows=4)
    buffer = ReplayBuffer(LAYOUT, 40)
    for chunk in chunks:
        buffer.add_chunk(chunk)
    assert buffer.written > 2 * buffer.capacity
    batch = buffer.sample(2000, np.random.default_rng(7), mode="insert")
    episode_ids, steps = ids(batch.rewards)
    drawn = set(zip(episode_ids.tolist(), steps.tolist(), strict=True))
    assert len(drawn) == len(buffer) <= 40
    assert min(episode_ids) >= 12 - 40 // 9 - 1
    assert max(episode_ids) == 11
    assert (11, 8) in drawn  # the newest transition
    for i, (e, t) in enumerate(zip(episode_ids, steps, strict=True)):  # histories across the ring end are exact
        np.testing.assert_array_equal(batch.inputs[i].numpy(), expected(episodes[e], "insert")[t])
        np.testing.assert_array_equal(batch.next_inputs[i].numpy(), expected(episodes[e], "insert")[t + 1])
    # exactly the transitions whose whole segment (context, rows, bootstrap) lies in the last 40 slots
    sizes = [c.n_rows + 1 - (c.n_context - min(LAYOUT.length - 1, c.first_step)) for c in chunks]
    live, used = 0, 0
    for chunk, size in zip(reversed(chunks), reversed(sizes), strict=True):
        used += size
        if used > 40:
            break
        live += chunk.n_new
    assert len(buffer) == live


def test_state_dict_round_trip_resumes_identically() -> None:
    _, chunks = make_episodes([9] * 8)
    buffer = ReplayBuffer(LAYOUT, 50)
    for chunk in chunks[:-3]:
        buffer.add_chunk(chunk)
    state = buffer.state_dict()
    restored = ReplayBuffer(LAYOUT, 50)
    restored.load_state_dict(state)
    assert (len(restored), restored.written, restored.added) == (len(buffer), buffer.written, buffer.added)
    for chunk in chunks[-3:]:  # both go on alike, through the ring's wrap
        buffer.add_chunk(chunk)
        restored.add_chunk(chunk)
    assert len(restored) == len(buffer)
    a = buffer.sample(64, np.random.default_rng(8), p_partial=0.5, mode="sample")
    b = restored.sample(64, np.random.default_rng(8), p_partial=0.5, mode="sample")
    for x, y in zip(a, b, strict=True):
        torch.testing.assert_close(x, y, rtol=0, atol=0)
    with pytest.raises(ValueError, match="does not fit"):
        ReplayBuffer(LAYOUT, 60).load_state_dict(state)


def test_refuses_chunks_without_enough_context_and_empty_sampling() -> None:
    _, chunks = make_episodes([12], chunk_rows=4)
    buffer = ReplayBuffer(LAYOUT, 100)
    with pytest.raises(ValueError, match="no transitions"):
        buffer.sample(4, np.random.default_rng(0))
    later = chunks[1]
    assert later.first_step >= LAYOUT.length
    assert later.n_context == LAYOUT.length
    cut = msgspec.structs.replace(
        later,
        n_context=1,
        full_obs=type(later.full_obs).from_numpy(later.full_obs.to_numpy()[2:]),
        partial_obs=type(later.partial_obs).from_numpy(later.partial_obs.to_numpy()[2:]),
        acted_partial=type(later.acted_partial).from_numpy(later.acted_partial.to_numpy()[2:]),
        actions=type(later.actions).from_numpy(later.actions.to_numpy()[2:]),
        log_probs=type(later.log_probs).from_numpy(later.log_probs.to_numpy()[2:]),
        rewards=type(later.rewards).from_numpy(later.rewards.to_numpy()[2:]),
        terminated=type(later.terminated).from_numpy(later.terminated.to_numpy()[2:]),
        truncated=type(later.truncated).from_numpy(later.truncated.to_numpy()[2:]),
    )
    with pytest.raises(ValueError, match="context rows"):
        buffer.add_chunk(cut)


def test_memory_per_slot() -> None:
    buffer = ReplayBuffer(LAYOUT, 1000)
    d, a = LAYOUT.obs_dim, LAYOUT.action_dim
    assert buffer.nbytes == 1000 * (4 * (2 * d + a + 3) + 8 + 3)  # float32 rows, rewards, versions; int64 segment
