"""What every acting process (simulated actors, robots) shares: its link to the run.

Weights by broadcast and by query (late joiners, lost broadcasts), MixingState, stop commands,
liveliness of learner and scheduler, the chunks it publishes and the credit they spend, and the
rejection log of everything it decodes.

Weights are checked against the run's own policy (spec and tensors from the task and the config,
never from the peer). Well-formed, right-shaped forged weights cannot be told from honest ones by
their content: keeping unauthorised publishers off the weights key is the router's access control.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from pogrl.actor.core import task_layout
from pogrl.actor.credit import CreditLedger
from pogrl.core import Bus, Subscription
from pogrl.learner.policy_spec import expected_policy_spec
from pogrl.policy.acting import AnyActingPolicy, TensorSignature, make_acting_policy
from pogrl.policy.teacher import TeacherActingPolicy, signature_with_teacher
from pogrl.proto import (
    ActorCredit,
    Command,
    Decoder,
    Keys,
    MixingState,
    PolicySpec,
    PolicyWeights,
    ProtocolError,
    TrajectoryBulk,
    TrajectoryChunk,
    encode,
)
from pogrl.proto.codec import CONTROL_MAX_BYTES
from pogrl.scheduler.report_check import report_bounds
from pogrl.services.config.settings import RunConfig
from pogrl.services.runtime.worker import RejectionLog

WEIGHTS_QUERY_TIMEOUT_S = 2.0
BATCH_STALL_S = 3.0  # at the per-version cap, how long the learner's count may stand still before stepping on
WEIGHTS_INBOX = 64  # weights messages held between two polls (the newest is all an actor needs)
WEIGHTS_ENVELOPE_BYTES = 64 * 1024  # names, spec and array headers of a weights message, generously
_DETAIL_CHARS = 200  # of a peer's value quoted in a rejection
BULK_MINOR = 8  # the protocol minor from which a learner takes TrajectoryBulk


def _brief(value: object) -> str:
    text = repr(value)
    return text if len(text) <= _DETAIL_CHARS else text[:_DETAIL_CHARS] + "..."


@dataclass(frozen=True)
class ExpectedWeights:
    """The weights the run's own learner publishes: its policy's spec and the tensors of that network (and of its
    teacher's, whose spec the run config gives)."""

    spec: PolicySpec
    tensors: TensorSignature
    teacher: PolicySpec | None = None

    @classmethod
    def of_run(cls, config: RunConfig) -> ExpectedWeights:
        layout = task_layout(config.make_task(), config.policy_history_length)
        spec = expected_policy_spec(config, layout)
        teacher = config.algorithm.teacher_spec(config.algo_settings, layout)
        return cls(spec, signature_with_teacher(spec, teacher), teacher)

    @property
    def max_bytes(self) -> int:
        """Twice the tensors' bytes and a generous envelope: larger weights payloads are refused uncopied."""
        tensor_bytes = sum(np.dtype(dtype).itemsize * math.prod(shape) for dtype, shape in self.tensors.values())
        return 2 * (tensor_bytes + WEIGHTS_ENVELOPE_BYTES)

    def check(self, weights: PolicyWeights) -> None:
        """Raise ProtocolError "spec" unless the weights are of this spec, with exactly these tensors.
        (NaN and infinity in a float tensor the decoder already refuses, as "nonfinite".)"""
        if weights.spec != self.spec:
            raise ProtocolError("spec", f"weights of spec {_brief(weights.spec)}, this run's is {self.spec}")
        names, expected = set(weights.tensors), set(self.tensors)
        if names != expected:
            raise ProtocolError("spec", f"weights lack tensors {_brief(sorted(expected - names))} and have "
                                        f"unknown ones {_brief(sorted(names - expected))}")
        for name, array in weights.tensors.items():
            dtype, shape = self.tensors[name]
            if array.dtype != dtype or tuple(array.shape) != shape:
                raise ProtocolError("spec", f"tensor {name} is {array.dtype}{_brief(array.shape)}, "
                                            f"the network needs {dtype}{list(shape)}")


class ActingLink:
    """`poll` once per loop turn; act only while `can_act`, with `policy` and `p_partial`; `send` chunks."""

    def __init__(self, bus: Bus, config: RunConfig, process_id: str, seed: int, label: str) -> None:
        self.bus, self.config, self.process_id, self.seed = bus, config, process_id, seed
        self.keys = Keys(config.run_id)
        self.rejections = RejectionLog(label)
        self.policy: AnyActingPolicy | None = None
        self.mixing: MixingState | None = None
        self._weights_decoder = Decoder(PolicyWeights)
        self._mixing_decoder = Decoder(MixingState, max_bytes=CONTROL_MAX_BYTES)
        self._command_decoder = Decoder(Command, max_bytes=CONTROL_MAX_BYTES)
        self.bounds = report_bounds(config.steps, config.chunk_rows, config.actors, config.envs_per_actor)
        self._alive: dict[str, set[str]] = {"learner": set(), "scheduler": set()}  # liveliness keys by role
        self._alive_lock = threading.Lock()
        self._subscriptions: tuple[Subscription, Subscription, Subscription] | None = None
        self.ledger = CreditLedger()
        self._chunk_key = self.keys.chunk(process_id)
        self._batch_cap = config.batch_steps_per_version
        self._cap_version, self._cap_start = -1, 0  # the version the cap counts for, and `stepped` when it began
        self._stall: tuple[float, int] | None = None  # at the cap: since when the learner's count stood still, and it
        self._expected: ExpectedWeights | None = None
        self._learner_appeared = False  # a learner token came since the last query: fetch its weights
        self.learner_minor = 0  # the protocol minor of the learner whose weights are held (0: older than 8)

    def open(self, wake: threading.Event) -> None:
        """Derive the run's policy, subscribe, announce this process, watch learner and scheduler, and fetch
        the current weights."""
        self._expected = expected = ExpectedWeights.of_run(self.config)
        self._weights_decoder = Decoder(PolicyWeights, max_bytes=expected.max_bytes)
        self._subscriptions = (
            self.bus.subscribe(self.keys.weights, wake=wake, maxsize=WEIGHTS_INBOX, max_bytes=expected.max_bytes),
            self.bus.subscribe(self.keys.mixing, wake=wake, max_bytes=CONTROL_MAX_BYTES),
            self.bus.subscribe(self.keys.command, wake=wake, max_bytes=CONTROL_MAX_BYTES))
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
                    self._learner_appeared = True  # Zenoh's thread: the query waits for `poll`
        return on_change

    def alive(self, role: str) -> bool:
        with self._alive_lock:
            return bool(self._alive[role])

    def _query_weights(self) -> None:
        for payload in self.bus.query(self.keys.weights, WEIGHTS_QUERY_TIMEOUT_S):
            self.take_weights(payload)

    def _take_learner_appeared(self) -> bool:
        with self._alive_lock:
            appeared, self._learner_appeared = self._learner_appeared, False
            return appeared

    def take_weights(self, payload: bytes) -> None:
        """Act with these weights if they are newer than the held ones and of the run's own policy; newer is
        by (epoch, version): a resumed learner (a newer epoch) may publish an older version. Never raises."""
        try:
            weights = self._weights_decoder.decode(payload, self.config.run_id)
        except ProtocolError as error:
            self.rejections.add(error)
            return
        held = self.policy
        if held is not None:
            if (weights.epoch, weights.version) == (held.epoch, held.version):
                return  # the same weights again: the broadcast and a query's answer
            if (weights.epoch, weights.version) < (held.epoch, held.version):
                self.rejections.counts["stale_weights"] += 1  # a replay or a late answer: counted, not logged
                return
        assert self._expected is not None, "open() first"
        try:
            self._expected.check(weights)
            seed, teacher = self.seed + weights.version, self._expected.teacher
            policy = (make_acting_policy(weights, seed) if teacher is None
                      else TeacherActingPolicy(weights, teacher, seed))
            if held is not None:
                policy.adopt(held)
        except ProtocolError as error:
            self.rejections.add(error)
            return
        except Exception as error:  # whatever building the policy raises, the actor goes on with the held one
            self.rejections.add(ProtocolError("spec", f"the acting policy cannot be built: {_brief(error)}"))
            return
        if held is not None and weights.epoch != held.epoch:
            with self._alive_lock:
                self._cap_version = -1  # a new learner incarnation collects its batch anew
        self.policy = policy
        self.learner_minor = weights.minor

    def poll(self, stop: threading.Event) -> bool:
        """Take what arrived (a `stop` command sets `stop`); False once the run is done."""
        assert self._subscriptions is not None, "open() first"
        weights, mixing, commands = self._subscriptions
        for sample in weights.inbox.drain():
            self.take_weights(sample.payload)
        self.rejections.take_drops(weights.inbox, mixing.inbox, commands.inbox)
        for sample in mixing.inbox.drain():
            try:
                state = self._mixing_decoder.decode(sample.payload, self.config.run_id)
                self.bounds.check_mixing(state)
                self.mixing = state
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
        behind = self.policy is not None and self.mixing is not None and (
            self.mixing.policy_version > self.policy.version)
        if self._take_learner_appeared() or behind:
            self._query_weights()  # the broadcast was lost or is late; a resumed learner's may be older
        return True

    @property
    def takes_bulk(self) -> bool:
        """Whether the learner whose weights this process acts with takes TrajectoryBulk (protocol minor 8 on)."""
        return self.learner_minor >= BULK_MINOR

    def send(self, chunks: Sequence[TrajectoryChunk | TrajectoryBulk]) -> None:
        """Publish chunks or bulks (reliably) and count them as spent credit until the learner has seen them."""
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
        "batch full" reaches it: the run is reproducible from its seed. Credits split the batch among
        several actors; this cap is the hard bound whatever a MixingState grants."""
        if self._batch_cap is None:
            return True
        with self._alive_lock:
            if version != self._cap_version:
                self._cap_version, self._cap_start = version, stepped
                self._stall = None
            if stepped - self._cap_start < self._batch_cap:
                return True
            if self._starved():
                self._cap_start, self._stall = stepped, None  # chunks were lost: step the missing ones again
                return True
            return False

    def _starved(self) -> bool:
        """At the cap or out of credit while the learner still accepts and its count has not moved for
        BATCH_STALL_S: some of this batch's chunks never reached it (dropped on arrival, or sent to a learner
        that died), and without more steps the run would wait forever. An honest run never gets here:
        every chunk arrives, and the batch fills."""
        assert self.mixing is not None
        now, count = time.monotonic(), self.mixing.global_samples
        if self._stall is None or self._stall[1] != count:
            self._stall = (now, count)
            return False
        return now - self._stall[0] >= BATCH_STALL_S

    @property
    def credit(self) -> ActorCredit | None:
        """This actor's credit line, when the run is paced by credits and the scheduler has granted it one."""
        credits = None if self.mixing is None else self.mixing.credits
        return None if credits is None else credits.get(self.process_id)

    def _within_credit(self, stepped: int) -> bool:
        """Only while the grant is not spent (no line yet: wait): off-policy the learner's ratio, on-policy
        this actor's share of the batch still needed. A scheduler that sends no credits (older ones): no
        credit limit, the `accepting` flag (and on-policy the per-version cap) alone paces."""
        assert self.mixing is not None
        if self.mixing.credits is None:
            return True
        credit = self.credit
        if credit is None:
            return False
        if self.ledger.allows(credit, stepped):
            return True
        if self.config.off_policy:
            return False
        with self._alive_lock:  # on-policy, chunks counted in flight may be lost (a learner restart): step on
            return self._starved()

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
