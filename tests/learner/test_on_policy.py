"""Rollout batches from adder chunks, and the OnPolicyLearner's counting and versioning."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
import torch

from pogrl.learner.gae import gae
from pogrl.learner.on_policy import OnPolicyLearner
from pogrl.learner.ppo import PPO, PPOConfig
from pogrl.learner.rollout import assemble
from pogrl.learner.views import View
from pogrl.policy.history import HistoryLayout
from pogrl.policy.networks import PolicyNet, load_tensors
from pogrl.proto import PROTOCOL_MAJOR, ProtocolError

LENGTH = 3
LAYOUT = HistoryLayout(obs_dim=3, action_dim=2, discrete=True, length=LENGTH)
GAMMA, LAM = 0.9, 0.8


def value_fn(inputs: torch.Tensor) -> torch.Tensor:
    """A fixed value function of the whole history (any NaN frame would poison it)."""
    weights = torch.linspace(-1.0, 1.0, inputs.shape[1])
    return inputs @ weights


def _view(episode: Any, view: View) -> tuple[np.ndarray, np.ndarray]:
    if view == "full":
        return episode.full, np.zeros(len(episode.full), bool)
    if view == "partial":
        return episode.partial, np.ones(len(episode.full), bool)
    return np.where(episode.flags[:, None], episode.partial, episode.full), episode.flags


# --- rollout.assemble -------------------------------------------------------------------------------


@pytest.mark.parametrize("end", ["terminated", "truncated", "cut"])
@pytest.mark.parametrize("view", ["acted", "full", "partial"])
def test_assemble_matches_the_uncut_episode(make_episode: Callable[..., Any], end: str, view: View) -> None:
    episode = make_episode(10, end=end, context=LENGTH, max_rows=4)
    chunks = episode.chunks
    assert [c.n_new for c in chunks] == [4, 4, 2]
    assert [c.n_context for c in chunks] == [0, LENGTH, LENGTH]  # later chunks repeat the last rows
    batch = assemble(chunks, LAYOUT, view, value_fn, GAMMA, LAM)

    assert batch.size == 10  # exactly the new rows, context rows never repeated
    torch.testing.assert_close(batch.actions, torch.from_numpy(episode.actions))
    torch.testing.assert_close(batch.log_probs, torch.from_numpy(episode.log_probs))
    obs, flags = _view(episode, view)
    histories = LAYOUT.build(obs, flags, episode.actions, 0)  # [11, input_dim] of the uncut episode
    assert torch.isfinite(batch.inputs).all()
    np.testing.assert_array_equal(batch.inputs.numpy(), histories[:10])
    np.testing.assert_array_equal(batch.partial.numpy(), flags[:10])

    values = value_fn(torch.from_numpy(histories)).numpy().astype(np.float64)
    np.testing.assert_allclose(batch.values.numpy(), values[:10], rtol=1e-6, atol=1e-6)
    expected_adv, expected_ret = [], []
    for start, stop in [(0, 4), (4, 8), (8, 10)]:
        terminated = end == "terminated" and stop == 10
        adv, ret = gae(episode.rewards[start:stop].astype(np.float64), values[start:stop], values[stop],
                       terminated, GAMMA, LAM)
        expected_adv.append(adv)
        expected_ret.append(ret)
    np.testing.assert_allclose(batch.advantages.numpy(), np.concatenate(expected_adv), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(batch.returns.numpy(), np.concatenate(expected_ret), rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("end", ["terminated", "truncated"])
def test_assemble_with_lambda_zero_equals_whole_episode_td_errors(make_episode: Callable[..., Any],
                                                                 end: str) -> None:
    """With lambda 0 the cut points are invisible: each cut bootstraps with the next row's value."""
    episode = make_episode(9, end=end, context=LENGTH, max_rows=2)
    batch = assemble(episode.chunks, LAYOUT, "acted", value_fn, GAMMA, 0.0)
    obs, flags = _view(episode, "acted")
    values = value_fn(torch.from_numpy(LAYOUT.build(obs, flags, episode.actions, 0))).numpy().astype(np.float64)
    adv, _ = gae(episode.rewards.astype(np.float64), values[:-1], values[-1], end == "terminated", GAMMA, 0.0)
    np.testing.assert_allclose(batch.advantages.numpy(), adv, rtol=1e-5, atol=1e-5)


def test_assemble_keeps_chunk_order_across_episodes(make_episode: Callable[..., Any]) -> None:
    a = make_episode(5, seed=1, actor_id="actor-a", max_rows=3)
    b = make_episode(2, seed=2, actor_id="actor-b", end="truncated")
    chunks = [a.chunks[0], b.chunks[0], a.chunks[1]]
    batch = assemble(chunks, LAYOUT, "full", value_fn, GAMMA, LAM)
    expected = np.concatenate([a.actions[:3], b.actions, a.actions[3:]])
    np.testing.assert_array_equal(batch.actions.numpy(), expected)
    assert batch.size == 7


# --- OnPolicyLearner --------------------------------------------------------------------------------

CONFIG = PPOConfig(batch_steps=8, minibatches=2, epochs=1, hidden=(8,))


def _learner(target: int = 16, discount: float | None = None, config: PPOConfig = CONFIG,
             max_policy_lag: int = 0) -> OnPolicyLearner:
    torch.manual_seed(0)
    algorithm = PPO(LAYOUT, config)
    return OnPolicyLearner("run", "learner", LAYOUT, algorithm, target_samples=target, seed=0, discount=discount,
                           max_policy_lag=max_policy_lag)


def test_accepted_samples_are_the_new_rows(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=100)
    episode = make_episode(7, max_rows=3)
    for chunk in episode.chunks:
        learner.ingest(chunk)
    assert [c.n_new for c in episode.chunks] == [3, 3, 1]
    assert learner.counters.accepted_samples == 7
    assert not learner.batch_full
    assert learner.accepting


def test_duplicate_is_rejected_counted_and_not_double_counted(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=100)
    episode = make_episode(6, max_rows=3, rewards=np.ones(6))
    learner.ingest(episode.chunks[0])
    with pytest.raises(ProtocolError) as info:
        learner.ingest(episode.chunks[0])
    assert info.value.reason == "duplicate"
    learner.ingest(episode.chunks[1])
    assert learner.counters.duplicates == 1
    assert learner.counters.accepted_samples == 6
    assert learner.episodes.completed == 1
    assert learner.episodes.mean_return() == pytest.approx(6.0)  # the duplicate's rewards not added twice
    assert learner.report().duplicates == 1


def test_same_seq_from_another_actor_is_not_a_duplicate(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=100)
    learner.ingest(make_episode(2, actor_id="actor-a").chunks[0])
    learner.ingest(make_episode(2, actor_id="actor-b").chunks[0])
    assert learner.counters.accepted_samples == 4
    assert learner.counters.duplicates == 0


def test_a_version_the_learner_never_published_is_over_the_lag(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=100)
    with pytest.raises(ProtocolError) as info:
        learner.ingest(make_episode(3, policy_version=1, rewards=[1, 1, 1]).chunks[0])
    assert info.value.reason == "policy_lag"
    assert learner.counters.dropped["policy_lag"] == 1
    assert learner.counters.accepted_samples == 0
    assert learner.episodes.completed == 1  # the episode happened, even if not trained on
    assert learner.report().dropped == {"policy_lag": 1}


def _advance(learner: OnPolicyLearner, make_episode: Callable[..., Any], versions: int, seq: int) -> int:
    """Run `versions` updates on one fresh 8-row chunk each; the next free seq."""
    for _ in range(versions):
        v = learner.counters.policy_version
        learner.ingest(make_episode(8, max_rows=8, seq=seq, episode_id=seq, policy_version=v).chunks[0])
        learner.update()
        seq += 1
    return seq


@pytest.mark.parametrize("max_lag", [0, 1, 2])
def test_samples_over_max_policy_lag_are_dropped_and_the_rest_trained_with_their_lag(
    make_episode: Callable[..., Any], max_lag: int
) -> None:
    learner = _learner(target=1000, max_policy_lag=max_lag)
    seq = _advance(learner, make_episode, 3, seq=0)  # the learner is at version 3
    accepted = [lag for lag in (3, 2, 1, 0) if lag <= max_lag]
    for version in range(4):  # lags 3, 2, 1, 0: two rows each
        chunk = make_episode(2, seq=seq, episode_id=seq, policy_version=version, seed=version).chunks[0]
        seq += 1
        if 3 - version in accepted:
            learner.ingest(chunk)
        else:
            with pytest.raises(ProtocolError, match="policy_lag"):
                learner.ingest(chunk)
    assert learner.counters.dropped["policy_lag"] == 3 - max_lag
    assert learner.report().dropped.get("policy_lag", 0) == 3 - max_lag
    metrics = learner.update()
    assert metrics["batch_samples"] == 2 * len(accepted)
    assert metrics["policy_lag/max"] == max_lag
    assert metrics["policy_lag/mean"] == pytest.approx(sum(accepted) / len(accepted))
    # the lag of what the update trained on: here the same samples, at the same version
    assert (metrics["lag/versions_mean"], metrics["lag/versions_max"]) == (metrics["policy_lag/mean"], max_lag)
    assert metrics["dropped/policy_lag"] == 3 - max_lag
    assert metrics["dropped/not_accepting"] == 0


def test_lag_is_reported_per_iteration(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=1000, max_policy_lag=1)
    learner.ingest(make_episode(8, max_rows=8).chunks[0])
    first = learner.update()
    assert (first["policy_lag/mean"], first["policy_lag/max"]) == (0, 0)
    learner.ingest(make_episode(6, max_rows=6, seq=1, episode_id=1, policy_version=0).chunks[0])  # in flight
    learner.ingest(make_episode(2, seq=2, episode_id=2, policy_version=1).chunks[0])
    second = learner.update()
    assert second["policy_lag/max"] == 1
    assert second["policy_lag/mean"] == pytest.approx(6 / 8)  # sample-weighted: 6 rows of lag 1, 2 of lag 0


def test_batch_full_update_and_done(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=16)
    assert learner.accepting
    assert not learner.done
    learner.ingest(make_episode(4, seed=1, seq=0, episode_id=0).chunks[0])
    assert not learner.batch_full
    learner.ingest(make_episode(5, seed=2, seq=1, episode_id=1, max_rows=5).chunks[0])
    assert learner.batch_full  # 9 >= 8: whole chunks, so a batch may overshoot
    assert not learner.accepting
    assert not learner.done
    with pytest.raises(ProtocolError) as info:  # full batch: a new chunk is not taken
        learner.ingest(make_episode(2, seed=3, seq=2, episode_id=2).chunks[0])
    assert info.value.reason == "not_accepting"
    assert learner.counters.dropped["not_accepting"] == 1
    assert learner.counters.accepted_samples == 9

    metrics = learner.update()
    assert learner.counters.iteration == 1
    assert learner.counters.policy_version == 1
    assert metrics["iteration"] == 1
    assert metrics["policy_version"] == 1
    assert metrics["batch_samples"] == 9
    assert metrics["global_samples"] == 9
    assert learner.weights().version == 1
    assert learner.weights().iteration == 1
    assert learner.accepting
    assert not learner.batch_full

    with pytest.raises(ProtocolError) as info:  # the old version is over the lag now
        learner.ingest(make_episode(2, seed=4, seq=3, episode_id=3, policy_version=0).chunks[0])
    assert info.value.reason == "policy_lag"
    learner.ingest(make_episode(8, seed=5, seq=4, episode_id=4, policy_version=1, max_rows=8).chunks[0])
    assert learner.counters.accepted_samples == 17
    assert not learner.accepting
    assert not learner.done  # the budget is reached but the batch is not trained yet
    learner.update()
    assert learner.done
    assert not learner.accepting
    assert learner.counters.policy_version == 2
    assert learner.report().done


def test_last_batch_smaller_than_minibatches_updates(make_episode: Callable[..., Any]) -> None:
    """The budget can be reached by a 1-row chunk: the final update must still work."""
    config = PPOConfig(batch_steps=8, minibatches=4, epochs=1, hidden=(8,))
    learner = _learner(target=9, config=config)
    learner.ingest(make_episode(8, seed=1, seq=0, max_rows=8).chunks[0])
    learner.update()
    learner.ingest(make_episode(1, seed=2, seq=1, episode_id=1, policy_version=1).chunks[0])
    assert not learner.accepting
    metrics = learner.update()
    assert metrics["batch_samples"] == 1
    assert learner.done
    assert all(torch.isfinite(p).all() for p in learner.algorithm.model.parameters())


def test_weights_load_into_a_fresh_policy(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=100)
    learner.ingest(make_episode(8, max_rows=8).chunks[0])
    learner.update()
    weights = learner.weights()
    assert weights.v == PROTOCOL_MAJOR
    assert weights.spec == learner.algorithm.policy.spec
    policy = PolicyNet(weights.spec)
    load_tensors(policy, weights.tensors)
    inputs = torch.randn(5, LAYOUT.input_dim)
    with torch.no_grad():
        torch.testing.assert_close(policy.distribution(inputs).logits,
                                   learner.algorithm.policy.distribution(inputs).logits)


def test_report_fields(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=100)
    report = learner.report()
    assert (report.run_id, report.learner_id) == ("run", "learner")
    assert (report.accepted_samples, report.iteration, report.policy_version) == (0, 0, 0)
    assert report.accepting
    assert not report.done
    assert report.episodes == 0
    assert report.return_last40 is None
    assert report.dropped == {}
    assert report.duplicates == 0
    learner.ingest(make_episode(3, rewards=[1, 2, 3]).chunks[0])
    learner.ingest(make_episode(2, rewards=[5, 5], seq=1, episode_id=1).chunks[0])
    report = learner.report()
    assert report.accepted_samples == 5
    assert report.episodes == 2
    assert report.return_last40 == pytest.approx(8.0)


def test_episode_return_counted_once_across_chunks(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=100, discount=0.5)
    episode = make_episode(7, max_rows=3, rewards=[1, 1, 1, 1, 1, 1, 1])
    for chunk in episode.chunks[:-1]:
        learner.ingest(chunk)
        assert learner.episodes.completed == 0
    learner.ingest(episode.chunks[-1])
    assert learner.episodes.completed == 1
    assert learner.episodes.mean_return() == pytest.approx(7.0)
    assert learner.episodes.mean_discounted_return() == pytest.approx(sum(0.5**t for t in range(7)))
    assert learner.reports_discounted


def test_episodes_stepped_after_the_budget_do_not_count(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=8, discount=0.5)
    learner.ingest(make_episode(9, seed=1, seq=0, episode_id=0, max_rows=9, rewards=[1] * 9).chunks[0])
    assert learner.counters.accepted_samples == 9  # the budget is spent, the last batch not yet trained
    before = (learner.episodes.completed, learner.episodes.mean_return())
    with pytest.raises(ProtocolError) as info:  # an episode the actor finished after the last sample
        learner.ingest(make_episode(2, seed=2, seq=1, episode_id=1, rewards=[50, 50]).chunks[0])
    assert info.value.reason == "not_accepting"
    assert learner.counters.dropped["not_accepting"] == 1
    assert (learner.episodes.completed, learner.episodes.mean_return()) == before == (1, 9.0)
    learner.update()
    assert learner.done


# --- asymmetric critic ------------------------------------------------------------------------------


def test_an_asymmetric_critic_values_the_full_view_while_the_policy_keeps_the_acted_one(
        make_episode: Callable[..., Any]) -> None:
    episode = make_episode(10, end="terminated", context=LENGTH, max_rows=4)
    batch = assemble(episode.chunks, LAYOUT, "acted", value_fn, GAMMA, LAM, critic_view="full")
    acted_obs, acted_flags = _view(episode, "acted")
    np.testing.assert_array_equal(batch.inputs.numpy(), LAYOUT.build(acted_obs, acted_flags, episode.actions, 0)[:10])
    full = LAYOUT.build(*_view(episode, "full"), episode.actions, 0)
    assert batch.critic_inputs is not None
    np.testing.assert_array_equal(batch.critic_inputs.numpy(), full[:10])
    assert batch.value_inputs is batch.critic_inputs
    values = value_fn(torch.from_numpy(full)).numpy().astype(np.float64)
    np.testing.assert_allclose(batch.values.numpy(), values[:10], rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(batch.partial.numpy(), acted_flags[:10])  # the acted view's flags
    half = batch.subset(torch.arange(5))
    assert half.critic_inputs is not None
    np.testing.assert_array_equal(half.critic_inputs.numpy(), full[:5])
    symmetric = assemble(episode.chunks, LAYOUT, "acted", value_fn, GAMMA, LAM)
    assert symmetric.critic_inputs is None
    assert symmetric.value_inputs is symmetric.inputs


def test_the_report_says_where_the_current_batch_began_also_after_a_resume(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=100)
    assert learner.report().iteration_start_samples == 0
    learner.ingest(make_episode(8, seed=1, max_rows=8).chunks[0])
    assert learner.report().iteration_start_samples == 0  # the first batch, full, not trained yet
    learner.update()
    learner.ingest(make_episode(3, seed=2, seq=1, episode_id=1, policy_version=1).chunks[0])
    report = learner.report()
    assert (report.accepted_samples, report.iteration, report.iteration_start_samples) == (11, 1, 8)
    resumed = _learner(target=100)
    resumed.load_state_dict(learner.state_dict())  # the batch in progress is not kept, nor counted
    report = resumed.report()
    assert (report.accepted_samples, report.iteration, report.iteration_start_samples) == (8, 1, 8)


def test_reports_say_where_the_batch_ends_and_what_each_actor_delivered(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=12)
    assert learner.report().sample_limit == 8  # batch_steps 8 from a count of 0
    learner.ingest(make_episode(5, seed=1, seq=3, episode_id=0, max_rows=5).chunks[0])
    report = learner.report()
    assert report.sample_limit == 8  # the batch in progress still ends there
    assert report.actors is not None
    assert {a: (e.accepted, e.seen_below) for a, e in report.actors.items()} == {"actor-0": (5, 4)}
    learner.ingest(make_episode(4, seed=2, seq=4, episode_id=1, max_rows=4).chunks[0])  # 9: full
    with pytest.raises(ProtocolError):
        learner.ingest(make_episode(3, seed=3, seq=5, episode_id=2, max_rows=3).chunks[0])
    report = learner.report()
    assert report.actors is not None
    assert (report.actors["actor-0"].accepted, report.actors["actor-0"].seen_below) == (9, 6)  # seen, not taken
    assert learner.counters.dropped_samples["not_accepting"] == 3
    learner.update()
    assert learner.report().sample_limit == 12  # 9 + 8, capped at the budget


def test_a_checkpoint_keeps_no_actor_count_of_the_batch_in_progress(make_episode: Callable[..., Any]) -> None:
    learner = _learner(target=100)
    learner.ingest(make_episode(8, seed=1, seq=0, episode_id=0, max_rows=8).chunks[0])
    learner.update()
    learner.ingest(make_episode(3, seed=2, seq=1, episode_id=1, max_rows=3, policy_version=1).chunks[0])
    resumed = _learner(target=100)
    resumed.load_state_dict(learner.state_dict())
    assert resumed.counters.accepted_samples == 8
    report = resumed.report()
    assert report.actors is not None
    assert (report.actors["actor-0"].accepted, report.actors["actor-0"].seen_below) == (8, 2)
    assert report.sample_limit == 16


def test_a_batch_is_whole_actor_steps(make_episode: Callable[..., Any]) -> None:
    torch.manual_seed(0)
    learner = OnPolicyLearner("run", "learner", LAYOUT, PPO(LAYOUT, CONFIG), target_samples=100, seed=0, step_rows=3)
    assert learner.report().sample_limit == 9  # batch_steps 8 in steps of 3 rows
    learner.ingest(make_episode(8, seed=1, seq=0, episode_id=0, max_rows=8).chunks[0])
    assert learner.accepting  # the last step's ninth row is still wanted
    learner.ingest(make_episode(1, seed=2, seq=1, episode_id=1, max_rows=1).chunks[0])
    assert learner.batch_full
    with pytest.raises(ValueError, match="step_rows"):
        OnPolicyLearner("run", "learner", LAYOUT, PPO(LAYOUT, CONFIG), target_samples=100, seed=0, step_rows=0)
