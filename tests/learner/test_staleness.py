"""Policy lag of trained-on samples: known answers for the accumulator, the replay and the off-policy core."""

from __future__ import annotations

import msgspec
import numpy as np
import pytest

from pogrl.actor.core import ActorCore, ActorSettings
from pogrl.actor.tasks import make_task
from pogrl.learner.off_policy import OffPolicyLearner
from pogrl.learner.replay import ReplayBatch, ReplayBuffer
from pogrl.learner.sac import SAC, SACConfig
from pogrl.learner.staleness import LAG_KEYS, PolicyLag, version_lag_metrics
from pogrl.policy.acting import ActingPolicy
from pogrl.scheduler import ConstantSchedule
from tests.learner.test_off_policy import chunks, make


def test_known_versions_give_known_mean_and_max_lag() -> None:
    lag = PolicyLag(iteration_updates=1000)
    lag.publish(1, 1000)
    lag.publish(2, 1800)  # a shorter iteration: the map, not the cadence, is used
    lag.observe(np.array([0, 1, 1, 2]), version_now=2, updates_now=2500)
    assert lag.metrics() == {"lag/updates_mean": (2500 + 1500 + 1500 + 700) / 4, "lag/updates_max": 2500.0,
                             "lag/versions_mean": 1.0, "lag/versions_max": 2.0}
    assert lag.metrics() == dict.fromkeys(LAG_KEYS)  # read once: the next iteration starts empty


def test_a_version_from_before_a_resume_is_taken_at_the_cadence() -> None:
    lag = PolicyLag(iteration_updates=100, published={})
    lag.observe(np.array([3, 5]), version_now=5, updates_now=520)
    assert lag.metrics() == {"lag/updates_mean": (220 + 20) / 2, "lag/updates_max": 220.0,
                             "lag/versions_mean": 1.0, "lag/versions_max": 2.0}


def test_the_replay_returns_the_version_that_acted_each_sampled_transition() -> None:
    actor, learner = make()
    stamped = [msgspec.structs.replace(c, policy_version=7 if i % 2 else 3)
               for i, c in enumerate(chunks(actor, learner, 30))]
    replay = ReplayBuffer(actor.layout, 4000)
    for chunk in stamped:
        replay.add_chunk(chunk)
    replay.sample(512, np.random.default_rng(0))
    assert set(replay.sampled_versions.tolist()) == {3, 7}
    restored = ReplayBuffer(actor.layout, 4000)
    restored.load_state_dict(replay.state_dict())
    assert np.array_equal(restored.version, replay.version)


def test_each_iteration_records_the_lag_of_what_its_updates_trained_on() -> None:
    actor, learner = make(iteration_updates=10, max_ahead=100)
    for chunk in chunks(actor, learner, 40):  # 80 samples of version 0: 40 updates due
        learner.ingest(chunk)
    records = []
    while len(records) < 2:
        metrics = learner.work(ConstantSchedule(0.0))
        if metrics is not None:
            records.append(metrics)
    # version 0 was published at update 0; version 1 at update 10: the samples are 0..9, then 10..19 updates old
    assert [records[0][k] for k in LAG_KEYS] == [4.5, 9.0, 0.0, 0.0]
    assert [records[1][k] for k in LAG_KEYS] == [14.5, 19.0, 1.0, 1.0]
    assert records[1]["policy_version"] == 2


@pytest.mark.parametrize("version", [0, 1])
def test_samples_of_the_newest_version_lag_only_the_updates_since_it(version: int) -> None:
    actor, learner = make(iteration_updates=10, max_ahead=100)
    learner.train_lag.publish(1, 0)
    learner.counters.policy_version = version
    for chunk in chunks(actor, learner, 40):
        learner.ingest(msgspec.structs.replace(chunk, policy_version=version))
    metrics = None
    while metrics is None:
        metrics = learner.work(ConstantSchedule(0.0))
    assert (metrics["lag/updates_max"], metrics["lag/versions_max"]) == (9.0, 0.0)


def test_version_lag_of_an_on_policy_batch() -> None:
    assert version_lag_metrics(np.repeat([0, 2], [30, 10])) == {"lag/versions_mean": 0.5, "lag/versions_max": 2.0}
    assert version_lag_metrics(np.zeros(0)) == {"lag/versions_mean": None, "lag/versions_max": None}


class _NoGradientSAC(SAC):
    """SAC whose update only counts: the cadence's bookkeeping at thousands of updates in a second."""

    def update(self, batch: ReplayBatch) -> dict[str, float]:
        self.num_updates += 1
        return {}


def test_the_lag_under_the_default_cadence_is_bounded_by_the_replay_and_the_cadence() -> None:
    defaults, buffer, rows = SACConfig(), 256, 8
    actor = ActorCore(make_task("gym:Pendulum-v1"), ActorSettings("run", "a", num_envs=2, history_length=2,
                                                                  chunk_rows=rows, seed=0))
    config = SACConfig(hidden=(4,), batch_size=8, buffer_size=buffer, learning_starts=64)
    sac = _NoGradientSAC(actor.layout, config, actor.action_space.low, actor.action_space.high)
    learner = OffPolicyLearner("run", "learner", actor.layout, sac, 4000, seed=0,
                               iteration_updates=defaults.iteration_updates, max_ahead_steps=defaults.max_ahead_steps)
    policy, records = ActingPolicy(learner.weights(), seed=0), []
    while not learner.done:  # weights reach the actor as soon as they are published
        if learner.accepting:
            for chunk in actor.step(policy, 0.0):
                learner.ingest(chunk)
        metrics = learner.work(ConstantSchedule(0.0))
        if metrics is not None:
            records.append(metrics)
            policy = ActingPolicy(learner.weights(), seed=0)
    # a replayed sample was acted at most `buffer + max_ahead_steps` steps of data ago (plus a chunk in flight
    # per env), by a policy published at most one iteration before that
    bound = config.updates_per_step * (buffer + defaults.max_ahead_steps + 2 * rows) + defaults.iteration_updates
    assert sac.num_updates > bound  # a lag counted from the first version would exceed it
    for record in records:
        assert 0 <= record["lag/updates_mean"] <= record["lag/updates_max"] <= bound
        assert record["lag/updates_max"] < (record["lag/versions_max"] + 1) * defaults.iteration_updates
    assert max(r["lag/versions_max"] for r in records) >= 1
