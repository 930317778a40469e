"""ZenohBus against a real router on loopback: pub/sub, large reliable payloads, queries, liveliness."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import pytest
import zenoh

from pogrl.core import Subscription
from pogrl.services.bus.zenoh_bus import ZenohBus, zenoh_config
from pogrl.services.config.settings import BusSettings

DEADLINE_S = 10.0


def wait_until(predicate: Callable[[], bool], timeout: float = DEADLINE_S, interval: float = 0.01) -> bool:
    """Poll predicate until true or the deadline passes."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return predicate()


def wait_delivery(publisher: ZenohBus, subscription: Subscription, key: str) -> None:
    """Subscriptions are declared asynchronously: publish probes until one arrives, then drop the probes."""
    deadline = time.monotonic() + DEADLINE_S
    while time.monotonic() < deadline:
        publisher.publish(key, b"probe", reliable=True)
        if subscription.inbox.get(timeout=0.05) is not None:
            break
    else:
        pytest.fail(f"no delivery on {key} within {DEADLINE_S}s")
    while subscription.inbox.get(timeout=0.2) is not None:  # late probes still in flight
        pass


@dataclass
class Net:
    endpoint: str
    router: ZenohBus
    a: ZenohBus
    b: ZenohBus
    client: Callable[[], ZenohBus]  # another client, closed with the fixture


@pytest.fixture(scope="module")
def net(free_port: Callable[[], int]) -> Iterator[Net]:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    opened: list[ZenohBus] = []

    def client() -> ZenohBus:
        bus = ZenohBus(BusSettings(mode="client", connect=[endpoint], connect_timeout_s=5.0))
        opened.append(bus)
        return bus

    try:
        opened.append(ZenohBus(BusSettings(mode="router", listen=[endpoint])))
        router = opened[0]
        yield Net(endpoint, router, client(), client(), client)
    finally:
        for bus in reversed(opened):
            bus.close()


def test_zenoh_config_is_explicit() -> None:
    config = zenoh_config(BusSettings(mode="client", connect=["tcp/127.0.0.1:7447"], connect_timeout_s=1.5))
    assert json.loads(config.get_json("mode")) == "client"
    assert json.loads(config.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(config.get_json("connect/timeout_ms")) == 1500
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False
    router = zenoh_config(BusSettings(mode="router", listen=["tcp/127.0.0.1:7447"]))
    assert json.loads(router.get_json("listen/endpoints")) == ["tcp/127.0.0.1:7447"]


def test_client_without_router_fails_fast(free_port: Callable[[], int]) -> None:
    started = time.monotonic()
    with pytest.raises(zenoh.ZError):
        ZenohBus(BusSettings(mode="client", connect=[f"tcp/127.0.0.1:{free_port()}"], connect_timeout_s=0.3))
    assert time.monotonic() - started < 5.0


def test_publish_subscribe(net: Net) -> None:
    wake = threading.Event()
    sub = net.b.subscribe("test/pubsub/*", wake=wake)
    try:
        wait_delivery(net.a, sub, "test/pubsub/probe")
        wake.clear()
        net.a.publish("test/pubsub/x", b"hello")
        sample = sub.inbox.get(timeout=DEADLINE_S)
        assert sample is not None
        assert (sample.key, sample.payload) == ("test/pubsub/x", b"hello")  # the concrete key, not the pattern
        assert wake.is_set()
    finally:
        sub.close()


def test_large_reliable_payload_arrives_intact(net: Net) -> None:
    sub = net.b.subscribe("test/large")
    try:
        wait_delivery(net.a, sub, "test/large")
        payload = bytes(range(256)) * (8 * 1024)  # 2 MiB
        assert len(payload) == 2 * 1024 * 1024
        net.a.publish("test/large", payload, reliable=True)
        sample = sub.inbox.get(timeout=DEADLINE_S)
        assert sample is not None
        assert len(sample.payload) == len(payload)
        assert sample.payload == payload
    finally:
        sub.close()


def test_queryable_answers_a_late_joiner(net: Net) -> None:
    current = {"value": b"weights-v1"}
    net.a.serve("test/weights", lambda: current["value"])
    net.a.serve("test/nothing", lambda: None)
    late = net.client()  # opened after the queryable was declared
    assert wait_until(lambda: late.query("test/weights", timeout=1.0) == [b"weights-v1"])
    current["value"] = b"weights-v2"
    assert late.query("test/weights", timeout=2.0) == [b"weights-v2"]  # provider's value at query time
    assert late.query("test/nothing", timeout=0.5) == []  # None: no reply
    late.close()


def test_liveliness_token_alive_and_watch(net: Net) -> None:
    owner = net.client()
    owner.token("test/alive/actor/owner")
    assert wait_until(lambda: net.b.alive("test/alive/**") == ["test/alive/actor/owner"])

    events: list[tuple[str, bool]] = []
    appeared, gone = threading.Event(), threading.Event()

    def on_change(key: str, alive: bool) -> None:
        events.append((key, alive))
        (appeared if alive else gone).set()

    net.b.watch_alive("test/alive/actor/*", on_change)
    assert appeared.wait(DEADLINE_S)  # a token present at watch time is reported
    owner.close()  # the owner leaving drops its token
    assert gone.wait(DEADLINE_S)
    assert events == [("test/alive/actor/owner", True), ("test/alive/actor/owner", False)]
    assert wait_until(lambda: net.b.alive("test/alive/**") == [])


def test_closing_a_token_reports_false(net: Net) -> None:
    changes: list[tuple[str, bool]] = []
    gone = threading.Event()

    def on_change(key: str, alive: bool) -> None:
        changes.append((key, alive))
        if not alive:
            gone.set()

    net.b.watch_alive("test/token/*", on_change)
    token = net.a.token("test/token/t")
    assert wait_until(lambda: ("test/token/t", True) in changes)
    token.close()
    assert gone.wait(DEADLINE_S)
    assert changes == [("test/token/t", True), ("test/token/t", False)]


def test_close_is_idempotent(net: Net) -> None:
    bus = net.client()
    bus.subscribe("test/idempotent")
    bus.token("test/idempotent/token")
    bus.close()
    bus.close()


def test_an_oversized_payload_is_counted_and_never_queued(net: Net) -> None:
    sub = net.b.subscribe("test/capped", max_bytes=1024)
    try:
        wait_delivery(net.a, sub, "test/capped")
        net.a.publish("test/capped", bytes(4096), reliable=True)
        net.a.publish("test/capped", b"after", reliable=True)  # reliable and in order: the big one came first
        sample = sub.inbox.get(timeout=DEADLINE_S)
        assert sample is not None
        assert sample.payload == b"after"
        assert sub.inbox.take_drops() == {"oversized": 1}
        assert sub.inbox.take_drops() == {}
    finally:
        sub.close()
