"""A synthetic run on a bus: what scheduler, learner and actors would publish, without training."""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import msgspec

from pogrl.core import Bus, Closeable
from pogrl.proto import PROTOCOL_MAJOR, Keys, LearnerMetrics, MixingState, SampleReport, Stats, encode

BATCH = 256


@dataclass
class SyntheticRun:
    bus: Bus
    run_id: str = "run"
    actors: int = 3
    target_samples: int = 8192
    n_mix: int = 4096
    iteration: int = 0
    tokens: list[Closeable] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.keys = Keys(self.run_id)

    def join_actors(self) -> None:
        for k in range(self.actors):
            self.tokens.append(self.bus.token(self.keys.alive("actor", f"actor-{k}")))

    def leave(self, k: int) -> None:
        self.tokens[k].close()

    def p_partial(self, samples: int) -> float:
        return min(1.0, samples / self.n_mix)

    def step(self) -> None:
        """One learner iteration's worth of messages."""
        self.iteration += 1
        i, samples, now = self.iteration, self.iteration * BATCH, time.time()
        p = self.p_partial(samples)
        done = samples >= self.target_samples
        self.bus.publish(self.keys.mixing, encode(MixingState(
            v=PROTOCOL_MAJOR, run_id=self.run_id, seq=i, global_samples=samples, target_samples=self.target_samples,
            iteration=i, policy_version=i, p_partial=p, phase="done" if done else "training", paused=False,
            accepting=not done)))
        ret = 20.0 + 150.0 * (1 - math.exp(-i / 8))
        self.bus.publish(self.keys.report, encode(SampleReport(
            v=PROTOCOL_MAJOR, run_id=self.run_id, learner_id="learner", accepted_samples=samples, iteration=i,
            policy_version=i, accepting=not done, done=done, episodes=4 * i, return_last40=ret,
            dropped={"policy_lag": i // 3}, duplicates=i // 10)))
        for k in range(self.actors):
            self.bus.publish(self.keys.stats("actor", f"actor-{k}"), encode(Stats(
                v=PROTOCOL_MAJOR, run_id=self.run_id, role="actor", process_id=f"actor-{k}", host="node-a",
                pid=4000 + k, time=now, policy_version=max(0, i - (k % 2)), steps=i * BATCH // self.actors,
                counters={"rejected/stale_weights": float(k)})))
        record: dict[str, float | None] = {
            "iteration": i, "policy_version": i, "global_samples": samples, "return_last40": ret,
            "return_last40/full": ret * 1.05 if p < 0.9 else None,
            "return_last40/mixed": ret * 0.9 if 0.05 < p < 0.95 else None,
            "return_last40/partial": ret * 0.8 if p > 0.1 else None,
            "mix/p_partial": p, "time/update_s": 0.02, "time/broadcast_s": 0.004,
            "policy_lag/mean": 0.25 * (i % 3), "policy_lag/max": float(i % 3), "dropped/policy_lag": i // 3,
        }
        self.bus.publish(self.keys.learner_metrics, msgspec.msgpack.encode(LearnerMetrics(
            v=PROTOCOL_MAJOR, run_id=self.run_id, learner_id="learner", iteration=i, time=now, record=record)))

    def run(self, stop: threading.Event, period_s: float, iterations: int) -> None:
        """Publish until stopped or `iterations` are done, one iteration per period."""
        while self.iteration < iterations and not stop.is_set():
            self.step()
            stop.wait(period_s)

    def close(self) -> None:
        for token in self.tokens:
            token.close()


def wait_until(predicate: object, timeout_s: float = 10.0, what: str = "condition") -> None:
    """Poll `predicate()` until true, failing after a deadline (no fixed sleeps)."""
    assert callable(predicate)
    deadline = time.monotonic() + timeout_s
    event = threading.Event()
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        event.wait(0.02)


def feed_synthetic_run(aggregator: Any, actors: int = 2, steps: int = 3) -> None:
    """Feed `aggregator` (through the API's own BusFeed on a memory bus) what a synthetic run of `actors`
    publishes over `steps` iterations."""
    from pogrl.services.bus.memory import MemoryBus, MemoryHub
    from pogrl.services.roles.api.feed import BusFeed

    bus = MemoryBus(MemoryHub())
    feed = BusFeed(bus, aggregator)
    subscriptions = feed._subscribe()
    run = SyntheticRun(bus, actors=actors)
    run.join_actors()
    for _ in range(steps):
        run.step()
    feed.drain(subscriptions)
    run.close()
    bus.close()
