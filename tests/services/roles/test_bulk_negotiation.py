"""Negotiating TrajectoryBulk: an actor sends bulks only to a learner whose weights say minor 8 or more, so a
learner of minor 7 (which decodes the chunk channel as TrajectoryChunk only) keeps getting plain chunks."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import msgspec

from pogrl.proto import (
    PROTOCOL_MAJOR,
    Decoder,
    Keys,
    MixingState,
    PolicyWeights,
    TrajectoryBulk,
    TrajectoryChunk,
    encode,
)
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import build_config
from pogrl.services.roles.actor_service import ActorService
from tests.services.roles.test_acting_link_weights import Linked, real_weights

CONFIG = build_config({"task": "cartpole", "mask": "1,3", "ppo": {"hidden": [8]}, "envs_per_actor": 2,
                       "chunk_rows": 8})
DEADLINE_S = 30.0
MINOR_7_LEARNER: Decoder[TrajectoryChunk] = Decoder(TrajectoryChunk)  # what a learner before minor 8 decodes
MINOR_8_LEARNER: Decoder[Any] = Decoder(TrajectoryChunk | TrajectoryBulk)  # type: ignore[arg-type]


def test_the_link_takes_bulks_only_from_weights_of_minor_8() -> None:
    linked = Linked(CONFIG)
    assert not linked.link.takes_bulk  # no weights yet
    weights = real_weights(CONFIG, version=1)
    assert weights.minor == 8  # the learner core says what it speaks
    linked.send(weights)
    assert linked.link.takes_bulk
    linked.send(msgspec.structs.replace(weights, epoch=1, minor=0))  # a minor-7 learner took over (resumed)
    assert not linked.link.takes_bulk


def mixing() -> bytes:
    return encode(MixingState(v=PROTOCOL_MAJOR, run_id=CONFIG.run_id, seq=1, global_samples=0,
                              target_samples=CONFIG.steps, iteration=0, policy_version=1, p_partial=0.5,
                              phase="training", paused=False, accepting=True))


@contextmanager
def actor_against(weights: PolicyWeights) -> Iterator[Any]:
    """An actor service stepping against a stand-in learner and scheduler that publish `weights`; yields the
    subscription on which its messages arrive and a call that broadcasts MixingState (as the scheduler does,
    again and again: the actor subscribes on its own thread). The actor is stopped on exit."""
    hub = MemoryHub()
    peer, keys = MemoryBus(hub), Keys(CONFIG.run_id)
    arrived = peer.subscribe(keys.all_chunks, maxsize=100_000)
    peer.serve(keys.weights, lambda: encode(weights))
    peer.token(keys.alive("learner", "learner"))
    peer.token(keys.alive("scheduler", "scheduler"))
    service = ActorService(MemoryBus(hub), CONFIG, "actor-0", 0)
    stop = threading.Event()
    thread = threading.Thread(target=service.run, args=(stop,), daemon=True)
    thread.start()
    try:
        yield arrived, lambda: peer.publish(keys.mixing, mixing())
    finally:
        stop.set()
        thread.join(DEADLINE_S)
        assert not thread.is_alive()
        peer.close()


def collect(link: tuple[Any, Any], rows: int) -> list[Any]:
    """Messages until they hold `rows` new rows, decoded by a minor-8 learner."""
    subscription, broadcast = link
    messages: list[Any] = []
    deadline = time.monotonic() + DEADLINE_S
    while sum(m.n_new for m in messages) < rows and time.monotonic() < deadline:
        broadcast()
        sample = subscription.inbox.get(timeout=0.1)
        if sample is not None:
            messages.append(MINOR_8_LEARNER.decode(sample.payload, CONFIG.run_id))
    assert sum(m.n_new for m in messages) >= rows, "the actor did not step"
    return messages


def test_an_actor_sends_a_minor_7_learner_plain_chunks_it_can_decode() -> None:
    old = msgspec.structs.replace(real_weights(CONFIG, version=1), minor=0)
    with actor_against(old) as arrived:
        messages = collect(arrived, 200)
    assert messages
    assert all(isinstance(m, TrajectoryChunk) for m in messages)
    for message in messages:
        assert MINOR_7_LEARNER.decode(encode(message), CONFIG.run_id) == message


def test_an_actor_sends_a_minor_8_learner_bulks() -> None:
    with actor_against(real_weights(CONFIG, version=1)) as arrived:
        messages = collect(arrived, 200)
    assert messages
    assert all(isinstance(m, TrajectoryBulk) for m in messages)
    assert all(m.n_rows >= CONFIG.chunk_rows * CONFIG.envs_per_actor for m in messages)
    assert [m.seq for m in messages] == sorted(m.seq for m in messages)
