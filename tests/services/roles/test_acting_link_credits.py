"""The acting link in an off-policy run: it steps only within its credit line, counts what it sent until
the learner has seen it, waits without a line, and keeps today's rules where no credits are sent."""

from __future__ import annotations

import threading

import msgpack
import numpy as np

from pogrl.actor.core import task_layout
from pogrl.learner.sac import SAC, SACConfig
from pogrl.policy.networks import tensors_from_module
from pogrl.proto import PROTOCOL_MAJOR, ActorCredit, Keys, MixingState, PolicyWeights, encode
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import build_config
from pogrl.services.roles.acting_link import ActingLink
from tests.proto.test_credit_fields import G

CONFIG = build_config({"task": "gym:Pendulum-v1", "algo": "sac", "obs": "full", "sac": {"hidden": [8]}})


def _mixing(credits: dict[str, ActorCredit] | None) -> bytes:
    return encode(MixingState(v=PROTOCOL_MAJOR, run_id=CONFIG.run_id, seq=1, global_samples=0,
                              target_samples=CONFIG.steps, iteration=0, policy_version=0, p_partial=0.0,
                              phase="training", paused=False, accepting=True, credits=credits))


class Linked:
    """An ActingLink for `actor-0` with a live learner and scheduler and SAC weights."""

    def __init__(self) -> None:
        hub = MemoryHub()
        self.link, self.other = ActingLink(MemoryBus(hub), CONFIG, "actor-0", 0, "actor actor-0"), MemoryBus(hub)
        self.keys, self.stop = Keys(CONFIG.run_id), threading.Event()
        self.sent = self.other.subscribe(self.keys.chunk("actor-0"))
        self.link.open(threading.Event())
        layout = task_layout(CONFIG.make_task(), CONFIG.policy_history_length)
        sac = SAC(layout, SACConfig(hidden=(8,)), np.array([-2.0], np.float32), np.array([2.0], np.float32))
        self.other.publish(self.keys.weights, encode(PolicyWeights(
            v=PROTOCOL_MAJOR, run_id=CONFIG.run_id, version=0, iteration=0, spec=sac.spec,
            tensors=tensors_from_module(sac.policy))))
        self.tokens = [self.other.token(self.keys.alive("learner", "l")),
                       self.other.token(self.keys.alive("scheduler", "s"))]

    def mixing(self, payload: bytes) -> None:
        self.other.publish(self.keys.mixing, payload)
        assert self.link.poll(self.stop)


def test_an_off_policy_actor_steps_only_within_its_grant() -> None:
    run = Linked()
    run.mixing(_mixing({}))
    assert not run.link.can_act(0)  # credit pacing, but no line for this actor yet: wait
    run.mixing(_mixing({"actor-1": ActorCredit(granted=40, accepted=0, seen_below=0)}))
    assert not run.link.can_act(0)  # another actor's line is not ours
    run.mixing(_mixing({"actor-0": ActorCredit(granted=4, accepted=0, seen_below=0)}))
    assert run.link.can_act(0)
    assert run.link.can_act(3)
    assert not run.link.can_act(4)  # 4 rows stepped (sent or not): the grant is spent
    assert run.link.credit_counters(4) == {"credit/granted": 4.0, "credit/spent": 4.0}


def test_sent_chunks_count_until_the_learner_has_seen_them() -> None:
    run = Linked()
    chunk = G.chunk(run_id=CONFIG.run_id)  # seq 42, 2 new rows
    run.link.send([chunk])
    assert len(run.sent.inbox.drain()) == 1
    run.mixing(_mixing({"actor-0": ActorCredit(granted=10, accepted=0, seen_below=0)}))
    assert run.link.credit_counters(8)["credit/spent"] == 8  # 8 stepped: 2 in flight + 6 not sent
    # the learner saw seq 42 (accepted its 2 rows) and earlier chunks of a predecessor (5 rows)
    run.mixing(_mixing({"actor-0": ActorCredit(granted=10, accepted=7, seen_below=43)}))
    assert run.link.credit_counters(8)["credit/spent"] == 13  # 7 accepted + 6 not sent
    assert not run.link.can_act(8)
    run.mixing(_mixing({"actor-0": ActorCredit(granted=14, accepted=7, seen_below=43)}))
    assert run.link.can_act(8)


def test_without_credits_in_the_mixing_state_the_accepting_flag_alone_paces() -> None:
    run = Linked()
    run.mixing(_mixing(None))  # an older scheduler: no credits field at all
    assert run.link.can_act(10**6)
    run.mixing(_mixing(None).replace(b"\xa9accepting\xc3", b"\xa9accepting\xc2"))  # accepting: false
    assert not run.link.can_act(0)


def test_a_hostile_credit_line_is_rejected_and_counted() -> None:
    run = Linked()
    run.mixing(_mixing({"actor-0": ActorCredit(granted=4, accepted=0, seen_below=0)}))
    raw = msgpack.unpackb(_mixing({"actor-0": ActorCredit(granted=4, accepted=0, seen_below=0)}))
    raw["credits"]["actor-0"] = {"granted": 10**6, "accepted": 10**7, "seen_below": 0}
    run.mixing(msgpack.packb(raw))
    assert run.link.rejections.counts == {"schema": 1}
    assert run.link.credit is not None
    assert run.link.credit.granted == 4  # the last valid line stands
