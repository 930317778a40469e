"""The actor process shell: MixingState and weights in, chunks out. Holds no training state."""

from __future__ import annotations

import logging
import threading
import time

import torch

from pogrl.actor.core import ActorCore, ActorSettings
from pogrl.core import Bus
from pogrl.proto import Keys
from pogrl.services.config.settings import RunConfig
from pogrl.services.roles.acting_link import ActingLink
from pogrl.services.runtime.worker import StatsPublisher

log = logging.getLogger("pogrl")
IDLE_WAIT_S = 0.2


def incarnation_base() -> int:
    """Microseconds since the epoch: chunk seqs and episode ids of a restarted actor start above any
    its predecessor used (it would need more than a million chunks a second to catch up), so the
    learner's (actor, seq) duplicate check holds across restarts."""
    return time.time_ns() // 1_000


def actor_seed(run_seed: int, actor_index: int, restart: int = 0) -> int:
    """Distinct, reproducible seeds per actor and per restart (a restarted actor plays new episodes)."""
    return (run_seed * 1_000 + actor_index) * 1_000 + restart


class ActorService:
    """`slowdown` is a fault-injection knob for tests (`pogrl actor --slowdown K`): after each step the
    actor waits K - 1 times as long as the step took, so it runs K times slower than it would."""

    def __init__(self, bus: Bus, config: RunConfig, process_id: str, actor_index: int, restart: int = 0,
                 slowdown: float = 1.0) -> None:
        if slowdown < 1.0:
            raise ValueError(f"slowdown must be at least 1, got {slowdown}")
        torch.set_num_threads(config.torch_threads)
        self.slowdown = slowdown
        self.bus = bus
        self.config = config
        self.process_id = process_id
        self.keys = Keys(config.run_id)
        seed = actor_seed(config.seed, actor_index, restart)
        self.seed = seed
        settings = ActorSettings(config.run_id, process_id, config.envs_per_actor, config.policy_history_length,
                                 config.chunk_rows, seed, id_base=incarnation_base())
        self.core = ActorCore(config.make_task(), settings)
        self.link = ActingLink(bus, config, process_id, seed, f"actor {process_id}")

    def run(self, stop: threading.Event) -> None:
        wake = threading.Event()
        link = self.link
        stats = StatsPublisher(self.bus, self.keys, "actor", self.process_id, self.config.stats_interval_s)
        link.open(wake)
        try:
            while not stop.is_set() and link.poll(stop):
                link.send(self.core.use_bulk(link.takes_bulk))  # as the learner's minor allows; held rows as chunks
                if not link.can_act(self.core.env_steps):
                    link.send(self.core.flush())  # rows stepped are delivered while the actor waits
                    stats.maybe_publish(self._version(), self.core.env_steps, self._counters())
                    wake.wait(IDLE_WAIT_S)
                    wake.clear()
                    continue
                assert link.policy is not None
                started = time.perf_counter()
                link.send(self.core.step(link.policy, link.p_partial))
                if self.slowdown > 1.0:
                    stop.wait((self.slowdown - 1.0) * (time.perf_counter() - started))
                stats.maybe_publish(link.policy.version, self.core.env_steps, self._counters())
        finally:
            stats.maybe_publish(self._version(), self.core.env_steps, self._counters(), force=True)
            self.core.close()

    def _counters(self) -> dict[str, float]:
        return {**self.link.rejection_counters(), **self.link.credit_counters(self.core.env_steps)}

    def _version(self) -> int:
        return 0 if self.link.policy is None else self.link.policy.version
