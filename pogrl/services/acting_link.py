"""What every acting process (simulated actors, robots) shares: its link to the run.

Weights by broadcast and by query (late joiners, lost broadcasts), MixingState, stop commands,
liveliness of learner and scheduler, and the rejection log of everything it decodes.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from pogrl.actor.policy import AnyActingPolicy, make_acting_policy
from pogrl.proto import Command, Decoder, Keys, MixingState, PolicyWeights, ProtocolError
from pogrl.services.bus import Bus, Subscription
from pogrl.services.settings import RunConfig
from pogrl.services.worker import RejectionLog

WEIGHTS_QUERY_TIMEOUT_S = 2.0


class ActingLink:
    """`poll` once per loop turn; act only while `can_act`, with `policy` and `p_partial`."""

    def __init__(self, bus: Bus, config: RunConfig, process_id: str, seed: int, label: str) -> None:
        self.bus, self.config, self.process_id, self.seed = bus, config, process_id, seed
        self.keys = Keys(config.run_id)
        self.rejections = RejectionLog(label)
        self.policy: AnyActingPolicy | None = None
        self.mixing: MixingState | None = None
        self._weights_decoder = Decoder(PolicyWeights)
        self._mixing_decoder, self._command_decoder = Decoder(MixingState), Decoder(Command)
        self._alive: dict[str, set[str]] = {"learner": set(), "scheduler": set()}  # liveliness keys by role
        self._alive_lock = threading.Lock()
        self._subscriptions: tuple[Subscription, Subscription, Subscription] | None = None

    def open(self, wake: threading.Event) -> None:
        """Subscribe, announce this process, watch learner and scheduler, and fetch the current weights."""
        self._subscriptions = (self.bus.subscribe(self.keys.weights, wake=wake),
                               self.bus.subscribe(self.keys.mixing, wake=wake),
                               self.bus.subscribe(self.keys.command, wake=wake))
        self.bus.token(self.keys.alive("actor", self.process_id))
        # no learner, or no scheduler (a frozen MixingState): the actor waits
        self.bus.watch_alive(self.keys.all_alive("learner"), self._watch("learner"))
        self.bus.watch_alive(self.keys.all_alive("scheduler"), self._watch("scheduler"))
        self._query_weights()

    def _watch(self, role: str) -> Callable[[str, bool], None]:
        def on_change(key: str, alive: bool) -> None:
            with self._alive_lock:
                (self._alive[role].add if alive else self._alive[role].discard)(key)
        return on_change

    def alive(self, role: str) -> bool:
        with self._alive_lock:
            return bool(self._alive[role])

    def _query_weights(self) -> None:
        for payload in self.bus.query(self.keys.weights, WEIGHTS_QUERY_TIMEOUT_S):
            self.take_weights(payload)

    def take_weights(self, payload: bytes) -> None:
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

    def poll(self, stop: threading.Event) -> bool:
        """Take what arrived (a `stop` command sets `stop`); False once the run is done."""
        assert self._subscriptions is not None, "open() first"
        weights, mixing, commands = self._subscriptions
        for sample in weights.inbox.drain():
            self.take_weights(sample.payload)
        for sample in mixing.inbox.drain():
            try:
                self.mixing = self._mixing_decoder.decode(sample.payload, self.config.run_id)
            except ProtocolError as error:
                self.rejections.add(error)
        for sample in commands.inbox.drain():
            try:
                if self._command_decoder.decode(sample.payload, self.config.run_id).command == "stop":
                    stop.set()
            except ProtocolError as error:
                self.rejections.add(error)
        if self.mixing is not None and self.mixing.phase == "done":
            return False
        if self.policy is not None and self.mixing is not None and self.mixing.policy_version > self.policy.version:
            self._query_weights()  # the broadcast was lost or is late
        return True

    def can_act(self) -> bool:
        state, policy = self.mixing, self.policy
        if state is None or policy is None:
            return False
        current = self.config.off_policy or policy.version == state.policy_version  # SAC acts on any version
        return (state.phase == "training" and not state.paused and state.accepting and current
                and self.alive("learner") and self.alive("scheduler"))

    @property
    def p_partial(self) -> float:
        """The share of steps to act on the partial view now (relabel mode: see RunConfig.acting_p_partial)."""
        assert self.mixing is not None
        return self.config.acting_p_partial(self.mixing.p_partial)

    def rejection_counters(self) -> dict[str, float]:
        return {f"rejected/{k}": float(v) for k, v in self.rejections.counts.items()}
