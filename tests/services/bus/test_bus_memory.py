"""The in-memory bus: key matching, pub/sub, inbox overflow, queryables and liveliness."""

from __future__ import annotations

import threading
from collections.abc import Iterator

import pytest

from pogrl.core import Sample
from pogrl.services.bus.memory import DEFAULT_INBOX, BoundedInbox, MemoryBus, MemoryHub, key_matches


@pytest.mark.parametrize(
    ("pattern", "key", "expected"),
    [
        ("pogrl/run/chunk", "pogrl/run/chunk", True),
        ("pogrl/run/chunk", "pogrl/run/chunks", False),
        ("pogrl/run/chunk", "pogrl/run", False),
        ("pogrl/run", "pogrl/run/chunk", False),
        ("pogrl/*/chunk", "pogrl/run/chunk", True),
        ("pogrl/*/chunk", "pogrl/a/b/chunk", False),
        ("pogrl/*", "pogrl", False),
        ("pogrl/run/chunk/*", "pogrl/run/chunk/actor-0", True),
        ("pogrl/**", "pogrl/run/chunk/actor-0", True),
        ("pogrl/**", "pogrl", True),  # ** matches zero chunks too
        ("pogrl/**/actor-0", "pogrl/run/chunk/actor-0", True),
        ("pogrl/**/actor-0", "pogrl/actor-0", True),
        ("pogrl/**/actor-0", "pogrl/run/actor-1", False),
        ("**", "anything/at/all", True),
        ("other/**", "pogrl/run", False),
    ],
)
def test_key_matches(pattern: str, key: str, expected: bool) -> None:
    assert key_matches(pattern, key) is expected


@pytest.fixture
def hub() -> MemoryHub:
    return MemoryHub()


@pytest.fixture
def buses(hub: MemoryHub) -> Iterator[tuple[MemoryBus, MemoryBus]]:
    a, b = MemoryBus(hub), MemoryBus(hub)
    yield a, b
    a.close()
    b.close()


def test_publish_reaches_matching_subscribers_on_another_bus(buses: tuple[MemoryBus, MemoryBus]) -> None:
    a, b = buses
    chunks = b.subscribe("pogrl/run/chunk/*")
    everything = b.subscribe("pogrl/**")
    weights = b.subscribe("pogrl/run/weights")
    a.publish("pogrl/run/chunk/actor-0", b"one")
    a.publish("pogrl/run/chunk/actor-1", b"two")
    assert chunks.inbox.drain() == [
        Sample("pogrl/run/chunk/actor-0", b"one"),
        Sample("pogrl/run/chunk/actor-1", b"two"),
    ]
    assert len(everything.inbox.drain()) == 2
    assert weights.inbox.get(timeout=0) is None


def test_closed_subscription_receives_nothing(buses: tuple[MemoryBus, MemoryBus]) -> None:
    a, b = buses
    sub = b.subscribe("k")
    sub.close()
    a.publish("k", b"x")
    assert sub.inbox.drain() == []


def test_inbox_overflow_is_counted_and_wakes(buses: tuple[MemoryBus, MemoryBus]) -> None:
    a, b = buses
    wake = threading.Event()
    sub = b.subscribe("k", maxsize=2, wake=wake)
    assert not wake.is_set()
    for i in range(5):
        a.publish("k", bytes([i]))
    assert wake.is_set()
    assert sub.inbox.overflow == 3
    assert [s.payload for s in sub.inbox.drain()] == [b"\x00", b"\x01"]  # the oldest kept, new ones dropped


def test_inbox_byte_cap_and_drops_by_reason(buses: tuple[MemoryBus, MemoryBus]) -> None:
    a, b = buses
    sub = b.subscribe("k", maxsize=1, max_bytes=3)
    a.publish("k", b"abcd")  # over the cap
    a.publish("k", b"abc")  # at the cap: kept
    a.publish("k", b"x")  # the inbox is full
    assert [s.payload for s in sub.inbox.drain()] == [b"abc"]
    assert sub.inbox.take_drops() == {"oversized": 1, "inbox_full": 1}
    assert sub.inbox.take_drops() == {}


def test_a_key_flooding_its_inbox_share_crowds_out_no_other_key(buses: tuple[MemoryBus, MemoryBus]) -> None:
    a, b = buses
    sub = b.subscribe("chunk/*", maxsize=100, per_key=3)
    for i in range(10):
        a.publish("chunk/flood", bytes([i]))
    a.publish("chunk/honest", b"h")
    assert [s.key for s in sub.inbox.drain()] == ["chunk/flood"] * 3 + ["chunk/honest"]
    assert sub.inbox.take_drops() == {"inbox_full": 7}
    a.publish("chunk/flood", b"again")  # drained: the key has its share again
    assert [s.payload for s in sub.inbox.drain()] == [b"again"]


def test_inbox_is_bounded_by_default() -> None:
    inbox = BoundedInbox()
    for i in range(DEFAULT_INBOX + 5):
        inbox.put(Sample("k", i.to_bytes(2, "big")))
    assert len(inbox.drain()) == DEFAULT_INBOX
    assert inbox.take_drops() == {"inbox_full": 5}


def test_inbox_drain_limit_and_get_timeout() -> None:
    inbox = BoundedInbox()
    for i in range(4):
        inbox.put(Sample("k", bytes([i])))
    assert len(inbox.drain(limit=3)) == 3
    assert inbox.get(timeout=0.01) == Sample("k", b"\x03")
    assert inbox.get(timeout=0.01) is None
    assert inbox.overflow == 0


def test_serve_and_query(buses: tuple[MemoryBus, MemoryBus]) -> None:
    a, b = buses
    current = {"value": b"v1"}
    handle = a.serve("pogrl/run/weights", lambda: current["value"])
    a.serve("pogrl/run/empty", lambda: None)
    assert b.query("pogrl/run/weights", timeout=1.0) == [b"v1"]
    current["value"] = b"v2"
    assert b.query("pogrl/run/weights", timeout=1.0) == [b"v2"]  # the provider's value at query time
    assert b.query("pogrl/run/empty", timeout=1.0) == []  # None means no reply
    assert b.query("pogrl/run/other", timeout=1.0) == []
    handle.close()
    assert b.query("pogrl/run/weights", timeout=1.0) == []


def test_tokens_alive_and_watch(buses: tuple[MemoryBus, MemoryBus]) -> None:
    a, b = buses
    events: list[tuple[str, bool]] = []
    actor0 = a.token("pogrl/run/alive/actor/0")
    b.token("pogrl/run/alive/learner/l")
    assert b.alive("pogrl/run/alive/**") == ["pogrl/run/alive/actor/0", "pogrl/run/alive/learner/l"]
    assert a.alive("pogrl/run/alive/actor/*") == ["pogrl/run/alive/actor/0"]

    watch = b.watch_alive("pogrl/run/alive/actor/*", lambda key, alive: events.append((key, alive)))
    assert events == [("pogrl/run/alive/actor/0", True)]  # present at watch time
    actor1 = a.token("pogrl/run/alive/actor/1")
    actor0.close()
    actor0.close()  # closing twice reports once
    assert events[1:] == [("pogrl/run/alive/actor/1", True), ("pogrl/run/alive/actor/0", False)]
    watch.close()
    actor1.close()
    assert len(events) == 3  # no callbacks after the watch is closed
    assert b.alive("pogrl/run/alive/actor/*") == []


def test_close_releases_tokens_and_subscriptions(hub: MemoryHub) -> None:
    owner, watcher = MemoryBus(hub), MemoryBus(hub)
    try:
        events: list[tuple[str, bool]] = []
        watcher.watch_alive("alive/**", lambda key, alive: events.append((key, alive)))
        owner.token("alive/a")
        owner.token("alive/b")
        sub = owner.subscribe("k")
        owner.close()
        assert watcher.alive("alive/**") == []
        assert sorted(events) == [("alive/a", False), ("alive/a", True), ("alive/b", False), ("alive/b", True)]
        watcher.publish("k", b"x")
        assert sub.inbox.drain() == []
        assert hub.subscriptions == []
        owner.close()  # a second close is harmless
    finally:
        watcher.close()
    assert hub.watchers == {}
    assert hub.tokens == {}
