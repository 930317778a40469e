"""Prometheus exposition: a registry per app; gauges and counters read from the status at scrape time,
histograms fed as messages arrive."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator

from prometheus_client import CollectorRegistry, Histogram
from prometheus_client.core import CounterMetricFamily, GaugeMetricFamily, InfoMetricFamily, Metric
from prometheus_client.registry import Collector

from pogrl.services.roles.api.aggregator import VIEWS, Snapshot

SIZE_BUCKETS = (64, 256, 1024, 4096, 16384, 65536, 262144, 1048576, 4194304, 16777216, 67108864)
LAG_BUCKETS = (0, 1, 2, 3, 5, 10, 20, 50)
SECONDS_BUCKETS = (0.001, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0)


class _StatusCollector(Collector):
    def __init__(self, snapshot: Callable[[], Snapshot]) -> None:
        self._snapshot = snapshot

    def collect(self) -> Iterator[Metric]:
        s = self._snapshot()
        yield InfoMetricFamily("pogrl_run", "The run this API watches.",
                               value={"run_id": s.run_id, "task": s.task, "algo": s.algo, "obs": s.obs})
        phase = GaugeMetricFamily("pogrl_phase", "1 for the run's current phase.", labels=["phase"])
        for name in ("unknown", "waiting", "training", "done"):
            phase.add_metric([name], 1.0 if s.phase == name else 0.0)
        yield phase
        yield CounterMetricFamily("pogrl_samples", "Samples the learner accepted (global counter).",
                                  value=s.global_samples)
        yield GaugeMetricFamily("pogrl_target_samples", "The run's sample budget.", value=s.target_samples)
        yield CounterMetricFamily("pogrl_updates", "Learner iterations (updates) completed.", value=s.iteration)
        yield GaugeMetricFamily("pogrl_policy_version", "Policy version being collected.", value=s.policy_version)
        yield GaugeMetricFamily("pogrl_paused", "1 while the run is paused.", value=float(s.paused))
        if s.p_partial is not None:
            yield GaugeMetricFamily("pogrl_p_partial", "Probability that a step acts on the partial view.",
                                    value=s.p_partial)
        if s.n_mix is not None:
            yield GaugeMetricFamily("pogrl_n_mix", "Samples until p_partial reaches 1 (guided).", value=s.n_mix)
        yield GaugeMetricFamily("pogrl_env_steps_per_second", "Environment steps per second, all alive actors.",
                                value=s.env_steps_per_s)
        yield GaugeMetricFamily("pogrl_samples_per_second", "Accepted samples per second.", value=s.samples_per_s)
        yield GaugeMetricFamily("pogrl_updates_per_second", "Learner updates per second.", value=s.updates_per_s)
        yield CounterMetricFamily("pogrl_episodes", "Completed training episodes.", value=s.episodes)
        returns = GaugeMetricFamily("pogrl_return_last40", "Mean return of the last 40 episodes, by view.",
                                    labels=["view"])
        if s.return_last40 is not None:
            returns.add_metric(["all"], s.return_last40)
        for view in VIEWS:
            value = s.return_last40_by_view.get(view)
            if value is not None:
                returns.add_metric([view], value)
        yield returns
        rejected = CounterMetricFamily("pogrl_rejected", "Messages rejected by any service, by reason.",
                                       labels=["reason"])
        for reason, count in sorted(s.rejected.items()):
            rejected.add_metric([reason], count)
        yield rejected
        dropped = CounterMetricFamily("pogrl_dropped", "Chunks the learner did not train on, by reason.",
                                      labels=["reason"])
        for reason, count in sorted(s.dropped.items()):
            dropped.add_metric([reason], count)
        yield dropped
        yield CounterMetricFamily("pogrl_duplicates", "Duplicate chunks the learner saw.", value=s.duplicates)
        sample_lag = GaugeMetricFamily("pogrl_sample_policy_lag", "Versions behind of the samples the learner "
                                       "accepted in its last iteration.", labels=["stat"])
        for stat, value in sorted(s.policy_lag.items()):
            if value is not None:
                sample_lag.add_metric([stat], value)
        yield sample_lag
        actors = GaugeMetricFamily("pogrl_actors", "Actors known to the API, by state.", labels=["state"])
        alive = sum(a.alive for a in s.actors)
        actors.add_metric(["alive"], alive)
        actors.add_metric(["dead"], len(s.actors) - alive)
        yield actors
        restarts = CounterMetricFamily("pogrl_actor_restarts", "Restarts seen per actor.", labels=["actor"])
        steps = CounterMetricFamily("pogrl_actor_steps", "Environment steps per actor.", labels=["actor"])
        lag = GaugeMetricFamily("pogrl_actor_policy_lag", "Versions an actor's policy is behind.", labels=["actor"])
        for a in s.actors:
            restarts.add_metric([a.id], a.restarts)
            steps.add_metric([a.id], a.steps)
            lag.add_metric([a.id], a.policy_lag)
        yield restarts
        yield steps
        yield lag
        messages = CounterMetricFamily("pogrl_api_messages", "Bus messages the API received, by channel.",
                                       labels=["channel"])
        for channel, count in sorted(s.messages.items()):
            messages.add_metric([channel], count)
        yield messages


class ApiMetrics:
    """The app's registry; also the aggregator's Observer (histograms)."""

    def __init__(self) -> None:
        self.registry = CollectorRegistry(auto_describe=True)
        self._lock = threading.Lock()
        self.message_size = Histogram("pogrl_message_size_bytes", "Size of bus messages received, by channel.",
                                      ["channel"], buckets=SIZE_BUCKETS, registry=self.registry)
        self.lag = Histogram("pogrl_policy_lag", "Versions an actor's policy was behind, per actor Stats.",
                             buckets=LAG_BUCKETS, registry=self.registry)
        self.update_seconds = Histogram("pogrl_update_seconds", "Learner update time per iteration.",
                                        buckets=SECONDS_BUCKETS, registry=self.registry)
        self.broadcast_seconds = Histogram(
            "pogrl_weight_broadcast_seconds", "Time the learner took to publish new weights, per iteration.",
            buckets=SECONDS_BUCKETS, registry=self.registry)

    def attach(self, snapshot: Callable[[], Snapshot]) -> None:
        self.registry.register(_StatusCollector(snapshot))

    # Observer
    def message(self, channel: str, size: int) -> None:
        self.message_size.labels(channel).observe(size)

    def policy_lag(self, lag: int) -> None:
        self.lag.observe(lag)

    def learner_record(self, record: dict[str, float | None]) -> None:
        update = record.get("time/update_s")
        if update is not None:
            self.update_seconds.observe(update)
        broadcast = record.get("time/broadcast_s")
        if broadcast is not None:
            self.broadcast_seconds.observe(broadcast)
