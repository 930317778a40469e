"""The acting link: weights, mixing and commands in; bad messages counted; acting gated on the run's state."""

from __future__ import annotations

import threading
import time

import pytest

from pogrl.actor.core import task_layout
from pogrl.core import Closeable
from pogrl.learner.trust_region.networks import PolicyAndValue
from pogrl.policy.networks import tensors_from_module
from pogrl.proto import PROTOCOL_MAJOR, Command, Keys, MixingState, PolicyWeights, encode
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import RunConfig, build_config
from pogrl.services.roles.acting_link import ActingLink


def _mixing(run_id: str, version: int, **fields: object) -> bytes:
    values: dict[str, object] = {"seq": version, "global_samples": 0, "target_samples": 100_000, "iteration": version,
                                 "policy_version": version, "p_partial": 0.5, "phase": "training", "paused": False,
                                 "accepting": True, **fields}
    return encode(MixingState(v=PROTOCOL_MAJOR, run_id=run_id, **values))  # type: ignore[arg-type]


def test_the_link_acts_only_with_current_weights_and_a_live_learner_and_scheduler() -> None:
    config = build_config({"task": "cartpole", "mask": "1", "obs": "guided", "guided_mode": "relabel",
                           "ppo": {"hidden": [4]}})  # the weights below are of the run's own spec
    hub, wake, stop = MemoryHub(), threading.Event(), threading.Event()
    link, other = ActingLink(MemoryBus(hub), config, "actor-0", 0, "actor actor-0"), MemoryBus(hub)
    keys = Keys(config.run_id)
    link.open(wake)
    model = PolicyAndValue(task_layout(config.make_task(), config.policy_history_length), (4,), "tanh")
    weights = PolicyWeights(v=PROTOCOL_MAJOR, run_id=config.run_id, version=1, iteration=1, spec=model.spec,
                            tensors=tensors_from_module(model.policy))
    other.publish(keys.weights, encode(weights))
    other.publish(keys.mixing, _mixing(config.run_id, 1))
    other.publish(keys.mixing, b"\xc1 not msgpack")
    assert link.poll(stop)
    assert link.policy is not None
    assert link.policy.version == 1
    assert link.rejections.counts == {"malformed": 1}
    assert not link.can_act()  # neither learner nor scheduler is alive yet
    learner, scheduler = other.token(keys.alive("learner", "l")), other.token(keys.alive("scheduler", "s"))
    assert link.can_act()
    assert link.p_partial == 0.0  # relabel mode acts on full views while mixing lasts
    scheduler.close()
    assert not link.can_act()
    learner.close()
    other.publish(keys.command, encode(Command(v=PROTOCOL_MAJOR, run_id=config.run_id, command="stop")))
    link.poll(stop)
    assert stop.is_set()
    other.publish(keys.mixing, _mixing(config.run_id, 1, phase="done"))
    assert not link.poll(stop)
    other.close()


def _linked_actor_with_weights() -> tuple[RunConfig, ActingLink, MemoryBus, Keys, list[Closeable]]:
    """actor-0's link on a memory bus (batches of 100), the peer bus that plays learner and scheduler, the
    run's keys, and the learner's and scheduler's liveliness tokens; version 1's weights are published."""
    config = build_config({"task": "cartpole", "ppo": {"hidden": [4], "batch_steps": 100}})
    hub = MemoryHub()
    link, other = ActingLink(MemoryBus(hub), config, "actor-0", 0, "actor actor-0"), MemoryBus(hub)
    keys = Keys(config.run_id)
    link.open(threading.Event())
    model = PolicyAndValue(task_layout(config.make_task(), config.policy_history_length), (4,), "tanh")
    other.publish(keys.weights, encode(PolicyWeights(v=PROTOCOL_MAJOR, run_id=config.run_id, version=1,
                                                     iteration=1, spec=model.spec,
                                                     tensors=tensors_from_module(model.policy))))
    tokens = [other.token(keys.alive("learner", "l")), other.token(keys.alive("scheduler", "s"))]
    return config, link, other, keys, tokens


def test_at_its_batch_cap_the_link_steps_again_only_when_the_learner_starves(monkeypatch: pytest.MonkeyPatch) -> None:
    """One batch per version, unless chunks were lost: then the learner accepts, its count stands still, and
    without more steps the run would wait forever."""
    from pogrl.services.roles import acting_link

    monkeypatch.setattr(acting_link, "BATCH_STALL_S", 0.2)
    config, link, other, keys, tokens = _linked_actor_with_weights()
    stop = threading.Event()

    def mixing(samples: int) -> None:
        other.publish(keys.mixing, _mixing(config.run_id, 1, global_samples=samples))
        assert link.poll(stop)

    mixing(0)
    assert link.can_act(0)
    assert not link.can_act(100)  # the cap: one batch of this version
    deadline, count = time.monotonic() + 0.5, 60
    while time.monotonic() < deadline:  # chunks still arriving: not starved, however long it takes
        assert not link.can_act(100)
        count += 1
        mixing(count)
    mixing(count + 1)
    assert not link.can_act(100)
    wait_until = time.monotonic() + 5.0
    while not link.can_act(100):  # the count stands still while the learner accepts: starved
        assert time.monotonic() < wait_until, "the link never stepped on"
        time.sleep(0.02)  # polling period of a deadline wait: the stall is measured in time
    assert link.can_act(150)
    assert not link.can_act(200)  # one more batch, then the cap again
    for token in tokens:
        token.close()
    other.close()


def test_an_on_policy_actor_steps_its_share_of_the_batch_and_never_past_the_cap(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Credits split the batch; a grant beyond the per-version cap (a forged MixingState) still stops at it."""
    from pogrl.proto import ActorCredit
    from pogrl.services.roles import acting_link

    config, link, other, keys, tokens = _linked_actor_with_weights()
    stop = threading.Event()

    def grant(granted: int | None, lines: bool = True) -> None:
        credits = None if granted is None else {"actor-0": ActorCredit(granted=granted, accepted=0, seen_below=0)}
        other.publish(keys.mixing, _mixing(config.run_id, 1, credits=credits if lines else {}))
        assert link.poll(stop)

    grant(0, lines=False)  # credit pacing without a line for this actor: wait
    assert not link.can_act(0)
    grant(40)
    assert link.can_act(0)  # the version's first step: the cap counts from here
    assert link.can_act(39)
    assert not link.can_act(40)  # its share spent: the other actors step the rest of the batch
    grant(10**6)
    assert link.can_act(99)
    assert not link.can_act(100)  # the per-version cap holds whatever is granted
    monkeypatch.setattr(acting_link, "BATCH_STALL_S", 0.2)
    grant(40)  # spent, and the learner's count stands still: its chunks were lost (a learner that died)
    wait_until = time.monotonic() + 5.0
    while not link.can_act(40):
        assert time.monotonic() < wait_until, "the link never stepped on"
        time.sleep(0.02)  # polling period of a deadline wait: the stall is measured in time
    other.publish(keys.mixing, _mixing(config.run_id, 1, global_samples=1,
                                       credits={"actor-0": ActorCredit(granted=40, accepted=0, seen_below=0)}))
    assert link.poll(stop)
    assert not link.can_act(41)  # the count moves again: the grant paces again
    grant(None)  # a scheduler that sends no credits: the accepting flag and the cap alone
    assert link.can_act(99)
    assert not link.can_act(100)
    for token in tokens:
        token.close()
    other.close()
