"""The status aggregator as pure logic: messages in (through a MemoryBus's inboxes), snapshot out."""

from __future__ import annotations

from collections.abc import Callable

import msgspec

from pogrl.proto import PROTOCOL_MAJOR, Command, Keys, MixingState, SampleReport, Stats, encode
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import RunConfig
from pogrl.services.roles.api.aggregator import Rate, StatusAggregator
from pogrl.services.roles.api.feed import BusFeed
from pogrl.services.roles.api.metrics import ApiMetrics

from .synthetic import SyntheticRun


def _feed(config: RunConfig) -> tuple[MemoryBus, StatusAggregator, Callable[[], None]]:
    """A bus, an aggregator and a function that drains the feed's inboxes into it (no thread)."""
    bus = MemoryBus(MemoryHub())
    aggregator = StatusAggregator(config, timeline_interval_s=0.0)
    feed = BusFeed(bus, aggregator)
    subscriptions = feed._subscribe()
    return bus, aggregator, lambda: feed.drain(subscriptions)


def test_a_run_of_messages_makes_the_status(config: RunConfig) -> None:
    bus, aggregator, drain = _feed(config)
    run = SyntheticRun(bus, actors=3)
    run.join_actors()
    for _ in range(5):
        run.step()
    drain()
    s = aggregator.snapshot()
    assert (s.run_id, s.task, s.algo, s.obs, s.phase) == ("run", "cartpole", "ppo", "guided", "training")
    assert (s.global_samples, s.target_samples, s.iteration, s.policy_version) == (1280, 8192, 5, 5)
    assert s.p_partial == 1280 / 4096
    assert s.n_mix == 4096
    assert s.return_last40 is not None
    assert s.return_last40 > 20
    assert s.return_last40_by_view["full"] is not None
    assert s.return_last40_by_view["partial"] is not None
    assert s.dropped == {"policy_lag": 1}
    assert s.policy_lag == {"mean": 0.5, "max": 2.0}  # the last (5th) iteration's record
    assert s.rejected == {"stale_weights": 0 + 1 + 2}
    assert [a.id for a in s.actors] == ["actor-0", "actor-1", "actor-2"]
    assert all(a.alive and a.host == "node-a" and a.restarts == 0 for a in s.actors)
    assert [a.policy_lag for a in s.actors] == [0, 1, 0]
    assert len(aggregator.records) == 5
    assert [r["iteration"] for r in aggregator.metrics_since(3, 100)] == [4, 5]
    assert len(aggregator.timeline) == 5
    run.close()
    drain()
    assert not any(a.alive for a in aggregator.snapshot().actors)
    bus.close()


def test_bad_messages_are_counted_not_raised(config: RunConfig) -> None:
    bus, aggregator, drain = _feed(config)
    keys = Keys("run")
    bus.publish(keys.mixing, b"\xc1 not msgpack")
    bus.publish(keys.report, msgspec.msgpack.encode({"type": "SampleReport", "v": 1}))
    other = Command(v=PROTOCOL_MAJOR, run_id="other-run", command="pause")
    bus.publish(keys.command, encode(other))
    bus.publish(keys.mixing, msgspec.msgpack.encode({"type": "MixingState", "v": 99, "run_id": "run"}))
    drain()
    s = aggregator.snapshot()
    assert s.rejected == {"malformed": 1, "schema": 1, "unknown_run": 1, "version": 1}
    assert s.phase == "unknown"
    bus.close()


def test_counters_no_learner_can_reach_and_stats_on_another_key_are_not_believed(config: RunConfig) -> None:
    bus, aggregator, drain = _feed(config)
    keys = Keys("run")
    run = SyntheticRun(bus, actors=1)
    run.join_actors()
    run.step()
    drain()
    honest = aggregator.snapshot()
    forged_report = SampleReport(v=PROTOCOL_MAJOR, run_id="run", learner_id="learner", accepted_samples=2**64 - 1,
                                 iteration=9, policy_version=9, accepting=True, done=True, episodes=0,
                                 return_last40=None, dropped={}, duplicates=0)
    forged_mixing = MixingState(v=PROTOCOL_MAJOR, run_id="run", seq=99, global_samples=2**63,
                                target_samples=config.steps, iteration=9, policy_version=9, p_partial=1.0,
                                phase="done", paused=False, accepting=False)
    posing = Stats(v=PROTOCOL_MAJOR, run_id="run", role="learner", process_id="learner", host="x", pid=1, time=1.0,
                   policy_version=0, steps=0)
    bus.publish(keys.report, encode(forged_report))
    bus.publish(keys.mixing, encode(forged_mixing))
    bus.publish(keys.stats("actor", "intruder"), encode(posing))
    drain()
    s = aggregator.snapshot()
    assert s.rejected == {"counter": 2, "key": 1, "stale_weights": 0}
    assert (s.global_samples, s.phase, s.iteration) == (honest.global_samples, honest.phase, honest.iteration)
    assert ("learner", "learner") not in aggregator.processes
    run.close()
    bus.close()


def test_restarts_and_liveliness_without_tokens(config: RunConfig) -> None:
    aggregator = StatusAggregator(config, actor_timeout_s=5.0)
    keys = Keys("run")

    def stats(pid: int, steps: int) -> bytes:
        return encode(Stats(v=PROTOCOL_MAJOR, run_id="run", role="actor", process_id="actor-0", host="h", pid=pid,
                            time=0.0, policy_version=0, steps=steps))

    aggregator.on_sample(keys.stats("actor", "actor-0"), stats(10, 100), now=100.0)
    aggregator.on_sample(keys.stats("actor", "actor-0"), stats(10, 300), now=102.0)
    assert aggregator.snapshot(now=102.0).actors[0].steps_per_s == 100.0
    aggregator.on_sample(keys.stats("actor", "actor-0"), stats(11, 5), now=103.0)  # a new process: a restart
    actor = aggregator.snapshot(now=104.0).actors[0]
    assert (actor.pid, actor.restarts, actor.alive) == (11, 1, True)
    assert aggregator.snapshot(now=104.0).restarts == 1
    assert not aggregator.snapshot(now=109.0).actors[0].alive  # no token, no Stats for longer than the timeout


def test_set_schedule_commands_seen_on_the_bus_move_the_n_mix_mark(config: RunConfig) -> None:
    aggregator = StatusAggregator(config)
    keys = Keys("run")
    command = Command(v=PROTOCOL_MAJOR, run_id="run", command="set_schedule", args={"n_mix": 1000})
    aggregator.on_sample(keys.command, encode(command))
    assert aggregator.snapshot().n_mix == 1000
    command = Command(v=PROTOCOL_MAJOR, run_id="run", command="set_schedule", args={"schedule": "partial"})
    aggregator.on_sample(keys.command, encode(command))
    s = aggregator.snapshot()
    assert (s.n_mix, s.schedule) == (None, "partial")
    assert [c["command"] for c in aggregator.commands] == ["set_schedule", "set_schedule"]


def test_reordered_and_replayed_messages_do_not_move_counters_back(config: RunConfig) -> None:
    bus, aggregator, drain = _feed(config)
    run = SyntheticRun(bus)
    run.step()
    run.step()
    drain()
    run.iteration = 0
    run.step()  # iteration 1 again: older counters, a replayed metrics record
    drain()
    s = aggregator.snapshot()
    assert (s.global_samples, s.iteration) == (512, 2)
    assert [r["iteration"] for r in aggregator.records] == [1, 2]
    bus.close()


def test_rate_over_a_window() -> None:
    rate = Rate(window_s=10.0)
    assert rate.per_second() == 0.0
    for t in range(20):
        rate.add(float(t), 5.0 * t)
    assert rate.per_second(now=19.0) == 5.0
    assert rate.per_second(now=100.0) == 0.0  # silent for a window
    rate.add(20.0, 0.0)  # the counter restarted
    assert rate.per_second() == 0.0


def test_histograms_observe_sizes_lag_and_learner_times(config: RunConfig) -> None:
    metrics = ApiMetrics()
    bus = MemoryBus(MemoryHub())
    aggregator = StatusAggregator(config, observer=metrics)
    feed = BusFeed(bus, aggregator)
    subscriptions = feed._subscribe()
    run = SyntheticRun(bus, actors=2)
    run.step()
    run.step()
    feed.drain(subscriptions)
    value = metrics.registry.get_sample_value
    assert value("pogrl_message_size_bytes_count", {"channel": "mixing"}) == 2
    assert value("pogrl_policy_lag_count") == 4
    assert value("pogrl_weight_broadcast_seconds_count") == 2
    assert value("pogrl_update_seconds_sum") == 0.04
    bus.close()
