"""The actor process shell: MixingState and weights in, chunks out. Holds no training state."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import torch

from pogrl.actor.core import ActorCore, ActorSettings
from pogrl.actor.policy import AnyActingPolicy, make_acting_policy
from pogrl.proto import Command, Decoder, Keys, MixingState, PolicyWeights, ProtocolError, encode
from pogrl.services.bus import Bus
from pogrl.services.settings import RunConfig
from pogrl.services.worker import RejectionLog, StatsPublisher

log = logging.getLogger("pogrl")
IDLE_WAIT_S = 0.2
WEIGHTS_QUERY_TIMEOUT_S = 2.0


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
        self.rejections = RejectionLog(f"actor {process_id}")
        self.policy: AnyActingPolicy | None = None
        self.mixing: MixingState | None = None
        self._weights_decoder = Decoder(PolicyWeights)
        self._alive: dict[str, set[str]] = {"learner": set(), "scheduler": set()}  # liveliness keys by role
        self._alive_lock = threading.Lock()

    def _watch(self, role: str) -> Callable[[str, bool], None]:
        def on_change(key: str, alive: bool) -> None:
            with self._alive_lock:
                (self._alive[role].add if alive else self._alive[role].discard)(key)
        return on_change

    @property
    def learner_alive(self) -> bool:
        with self._alive_lock:
            return bool(self._alive["learner"])

    @property
    def scheduler_alive(self) -> bool:
        """Without a scheduler the MixingState is frozen (count, p_partial, pacing): the actor waits."""
        with self._alive_lock:
            return bool(self._alive["scheduler"])

    def _take_weights(self, payload: bytes) -> None:
        try:
            weights = self._weights_decoder.decode(payload, self.config.run_id)
        except ProtocolError as error:
            self.rejections.add(error)
            return
        if self.policy is None or weights.version > self.policy.version:
            try:
                policy = make_acting_policy(weights, self.seed + weights.version)
            except ValueError as error:
                self.rejections.add(ProtocolError("shape", str(error)))
                return
            if self.policy is not None:
                policy.adopt(self.policy)
            self.policy = policy

    def acting_p_partial(self, state: MixingState) -> float:
        return self.config.acting_p_partial(state.p_partial)

    def can_act(self) -> bool:
        state, policy = self.mixing, self.policy
        if state is None or policy is None:
            return False
        current = self.config.off_policy or policy.version == state.policy_version  # SAC acts on any version
        return (state.phase == "training" and not state.paused and state.accepting and current and self.learner_alive
                and self.scheduler_alive)

    def run(self, stop: threading.Event) -> None:
        wake = threading.Event()
        weights = self.bus.subscribe(self.keys.weights, wake=wake)
        mixing = self.bus.subscribe(self.keys.mixing, wake=wake)
        commands = self.bus.subscribe(self.keys.command, wake=wake)
        mixing_decoder, command_decoder = Decoder(MixingState), Decoder(Command)
        stats = StatsPublisher(self.bus, self.keys, "actor", self.process_id, self.config.stats_interval_s)
        self.bus.token(self.keys.alive("actor", self.process_id))
        self.bus.watch_alive(self.keys.all_alive("learner"), self._watch("learner"))  # no learner: actors pause
        self.bus.watch_alive(self.keys.all_alive("scheduler"), self._watch("scheduler"))  # nor without a scheduler
        for payload in self.bus.query(self.keys.weights, WEIGHTS_QUERY_TIMEOUT_S):
            self._take_weights(payload)
        chunk_key = self.keys.chunk(self.process_id)
        try:
            while not stop.is_set():
                for sample in weights.inbox.drain():
                    self._take_weights(sample.payload)
                for sample in mixing.inbox.drain():
                    try:
                        state = mixing_decoder.decode(sample.payload, self.config.run_id)
                    except ProtocolError as error:
                        self.rejections.add(error)
                        continue
                    self.mixing = state
                for sample in commands.inbox.drain():
                    try:
                        if command_decoder.decode(sample.payload, self.config.run_id).command == "stop":
                            stop.set()
                    except ProtocolError as error:
                        self.rejections.add(error)
                if self.mixing is not None and self.mixing.phase == "done":
                    break
                if self.policy is not None and self.mixing is not None \
                        and self.mixing.policy_version > self.policy.version:
                    for payload in self.bus.query(self.keys.weights, WEIGHTS_QUERY_TIMEOUT_S):
                        self._take_weights(payload)
                if not self.can_act():
                    for chunk in self.core.flush():
                        self.bus.publish(chunk_key, encode(chunk), reliable=True)
                    wake.wait(IDLE_WAIT_S)
                    wake.clear()
                    continue
                assert self.policy is not None
                assert self.mixing is not None
                started = time.perf_counter()
                for chunk in self.core.step(self.policy, self.acting_p_partial(self.mixing)):
                    self.bus.publish(chunk_key, encode(chunk), reliable=True)
                if self.slowdown > 1.0:
                    stop.wait((self.slowdown - 1.0) * (time.perf_counter() - started))
                stats.maybe_publish(self.policy.version, self.core.env_steps,
                                    {f"rejected/{k}": float(v) for k, v in self.rejections.counts.items()})
        finally:
            self.core.close()
