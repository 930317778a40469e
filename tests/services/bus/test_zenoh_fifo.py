"""The Zenoh FIFO-channel inbox: every sample in order through a real session, the service woken, per-key and
size limits counted at the drain, and the bell thread ended by close."""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
import zenoh

from pogrl.services.bus.zenoh_bus import FifoInbox, ZenohBus
from pogrl.services.config.settings import BusSettings

DEADLINE_S = 10.0


@pytest.fixture
def pair(free_port: Callable[[], int]) -> Iterator[tuple[ZenohBus, ZenohBus]]:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    listener = ZenohBus(BusSettings(mode="peer", listen=[endpoint]))
    dialer = ZenohBus(BusSettings(mode="peer", connect=[endpoint]))
    try:
        yield listener, dialer
    finally:
        dialer.close()
        listener.close()


def test_every_sample_arrives_in_order_and_wakes_the_service(pair: tuple[ZenohBus, ZenohBus]) -> None:
    receiver, sender = pair
    wake = threading.Event()
    subscription = receiver.subscribe("t/fifo/*", maxsize=64, wake=wake)
    deadline = time.monotonic() + DEADLINE_S
    while subscription.inbox.get(timeout=0.05) is None:  # subscriptions are declared asynchronously
        assert time.monotonic() < deadline, "no delivery"
        sender.publish("t/fifo/probe", b"probe", reliable=True)
    while subscription.inbox.get(timeout=0.2) is not None:  # late probes
        pass
    wake.clear()
    sent = [f"{i:05d}".encode() for i in range(3000)]  # far more than the 64-slot channel: Zenoh waits for drains
    publisher = threading.Thread(target=lambda: [sender.publish("t/fifo/a", p, reliable=True) for p in sent])
    publisher.start()
    got: list[bytes] = []
    deadline = time.monotonic() + DEADLINE_S
    while len(got) < len(sent) and time.monotonic() < deadline:
        assert wake.wait(DEADLINE_S), "the bell never rang"
        wake.clear()
        got += [s.payload for s in subscription.inbox.drain()]
    publisher.join(DEADLINE_S)
    assert got == sent
    assert subscription.inbox.take_drops() == {}
    subscription.close()


class _Channel:
    """A stand-in for a zenoh Handler: try_recv, and recv that blocks until an item or the close."""

    def __init__(self) -> None:
        self.items: queue.Queue[Any] = queue.Queue()
        self.closed = threading.Event()

    def try_recv(self) -> Any:
        try:
            return self.items.get_nowait()
        except queue.Empty:
            return None

    def recv(self) -> Any:
        while not self.closed.is_set():
            try:
                return self.items.get(timeout=0.01)
            except queue.Empty:
                continue
        raise zenoh.ZError("channel is empty and closed")


class _Subscriber:
    def __init__(self) -> None:
        self.handler = _Channel()

    def undeclare(self) -> None:
        self.handler.closed.set()


class _Payload:
    def __init__(self, data: bytes) -> None:
        self.data = data

    def __len__(self) -> int:
        return len(self.data)

    def to_bytes(self) -> bytes:
        return self.data


class _Sample:
    def __init__(self, key: str, data: bytes) -> None:
        self.key_expr, self.payload = key, _Payload(data)


def _inbox(**limits: Any) -> tuple[FifoInbox, _Subscriber, _Subscriber, threading.Event]:
    data, bell, wake = _Subscriber(), _Subscriber(), threading.Event()
    return FifoInbox(data, bell, wake, **limits), data, bell, wake


def test_per_key_and_size_limits_drop_and_count_at_the_drain() -> None:
    inbox, data, _bell, _ = _inbox(max_bytes=8, per_key=5)
    for i in range(50):
        data.handler.items.put(_Sample("k/flood", b"x%d" % i))
    data.handler.items.put(_Sample("k/big", b"y" * 9))
    for i in range(3):
        data.handler.items.put(_Sample("k/honest", b"h%d" % i))
    taken = inbox.drain()
    assert [s.payload for s in taken if s.key == "k/flood"] == [b"x%d" % i for i in range(5)]
    assert [s.payload for s in taken if s.key == "k/honest"] == [b"h0", b"h1", b"h2"]
    assert inbox.take_drops() == {"inbox_full": 45, "oversized": 1}
    assert inbox.take_drops() == {}
    inbox.close()


def test_the_bell_wakes_the_service_and_close_ends_its_thread() -> None:
    inbox, data, bell, wake = _inbox(max_bytes=None, per_key=None)
    data.handler.items.put(_Sample("k", b"1"))
    bell.handler.items.put(_Sample("k", b"1"))
    assert wake.wait(DEADLINE_S)
    assert inbox.get(timeout=0.0) is not None
    assert inbox.get(timeout=0.05) is None  # nothing more: get gives up at its timeout
    inbox.close()
    assert not inbox._ringer.is_alive()


def test_a_drain_stopped_at_its_limit_wakes_the_service_again() -> None:
    inbox, data, _, wake = _inbox(max_bytes=None, per_key=None)
    for i in range(3):
        data.handler.items.put(_Sample("k", b"%d" % i))
    assert [s.payload for s in inbox.drain(limit=2)] == [b"0", b"1"]
    assert wake.is_set()
    assert [s.payload for s in inbox.drain()] == [b"2"]
    inbox.close()
