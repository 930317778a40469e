"""What every acting process (simulated actors, robots) shares: its link to the run.

Weights by broadcast and by query (late joiners, lost broadcasts), MixingState, stop commands,
liveliness of learner and scheduler, the chunks it publishes and the credit they spend (off-policy),
and the rejection log of everything it decodes.
"""

from __future__ import annotations

import threading
from collections.abc import Callable

from pogrl.actor.credit import CreditLedger
from pogrl.actor.policy import AnyActingPolicy, make_acting_policy
from pogrl.proto import (
    ActorCredit,
    Command,
    Decoder,
    Keys,
    MixingState,
    PolicyWeights,
    ProtocolError,
    TrajectoryChunk,
    encode,
)
from pogrl.services.bus import Bus, Subscription
from pogrl.services.settings import RunConfig
from pogrl.services.worker import RejectionLog

WEIGHTS_QUERY_TIMEOUT_S = 2.0


class ActingLink:
    """`poll` once per loop turn; act only while `can_act`, with `policy` and `p_partial`; `send` chunks."""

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
        self.ledger = CreditLedger()
        self._chunk_key = self.keys.chunk(process_id)
        self._batch_cap = config.batch_steps_per_version
        self._cap_version, self._cap_start = -1, 0  # the version the cap counts for, and `stepped` when it began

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
                if role == "learner" and alive:
                    self._cap_version = -1  # a (re)started learner collects its batch anew: so may we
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

    def send(self, chunks: list[TrajectoryChunk]) -> None:
        """Publish chunks (reliably) and count them as spent credit until the learner has seen them."""
        for chunk in chunks:
            self.bus.publish(self._chunk_key, encode(chunk), reliable=True)
            self.ledger.sent(chunk)

    def can_act(self, stepped: int = 0) -> bool:
        """Whether to take the next step; `stepped`: rows this process has stepped so far (credit pacing)."""
        state, policy = self.mixing, self.policy
        if state is None or policy is None:
            return False
        current = self.config.off_policy or policy.version == state.policy_version  # SAC acts on any version
        return (state.phase == "training" and not state.paused and state.accepting and current
                and self._within_credit(stepped) and self._within_batch(policy.version, stepped)
                and self.alive("learner") and self.alive("scheduler"))

    def _within_batch(self, version: int, stepped: int) -> bool:
        """On-policy without policy lag: at most one batch of steps per policy version (the last vector step
        may go past it), so a lone actor hands the learner the same batches however late the learner's
        "batch full" reaches it: the run is reproducible from its seed. Several actors still race for
        the batch, and the learner's `accepting` flag stops them."""
        if self._batch_cap is None:
            return True
        with self._alive_lock:
            if version != self._cap_version:
                self._cap_version, self._cap_start = version, stepped
            return stepped - self._cap_start < self._batch_cap

    @property
    def credit(self) -> ActorCredit | None:
        """This actor's credit line, when the run is paced by credits and the scheduler has granted it one."""
        credits = None if self.mixing is None else self.mixing.credits
        return None if credits is None else credits.get(self.process_id)

    def _within_credit(self, stepped: int) -> bool:
        """Off-policy: only while the grant is not spent (no line yet: wait). On-policy, or a scheduler
        that sends no credits (older ones): no credit limit, the `accepting` flag alone paces."""
        assert self.mixing is not None
        if not self.config.off_policy or self.mixing.credits is None:
            return True
        credit = self.credit
        return credit is not None and self.ledger.allows(credit, stepped)

    def credit_counters(self, stepped: int) -> dict[str, float]:
        """For Stats: this actor's grant and what it has spent of it (empty without a credit line)."""
        credit = self.credit
        if credit is None:
            return {}
        return {"credit/granted": float(credit.granted), "credit/spent": float(self.ledger.spent(credit, stepped))}

    @property
    def p_partial(self) -> float:
        """The share of steps to act on the partial view now (relabel mode: see RunConfig.acting_p_partial)."""
        assert self.mixing is not None
        return self.config.acting_p_partial(self.mixing.p_partial)

    def rejection_counters(self) -> dict[str, float]:
        return {f"rejected/{k}": float(v) for k, v in self.rejections.counts.items()}
