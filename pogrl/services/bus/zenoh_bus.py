"""The Zenoh implementation of the bus. The only module that builds a zenoh.Config."""

from __future__ import annotations

import contextlib
import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import zenoh

from pogrl.core import Closeable, LivelinessCallback, Sample, Subscription
from pogrl.proto import RejectReason
from pogrl.services.bus.memory import DEFAULT_INBOX
from pogrl.services.bus.zenoh_security import security_inserts
from pogrl.services.config.settings import BusSettings

RECONNECT_RETRY = {"period_init_ms": 250, "period_max_ms": 1000, "period_increase_factor": 2}


def zenoh_config(settings: BusSettings) -> zenoh.Config:
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps(settings.mode))
    config.insert_json5("scouting/multicast/enabled", json.dumps(settings.multicast_scouting))
    if settings.listen:
        config.insert_json5("listen/endpoints", json.dumps(settings.listen))
    if settings.connect:
        config.insert_json5("connect/endpoints", json.dumps(settings.connect))
    if settings.mode == "client":
        config.insert_json5("connect/timeout_ms", json.dumps(int(settings.connect_timeout_s * 1000)))
        # a client whose router went away reconnects by itself (and redeclares its subscriptions and tokens);
        # Zenoh's default backoff of up to 4 s would keep it away that long after the router is back
        config.insert_json5("connect/retry", json.dumps(RECONNECT_RETRY))
    for key, value in security_inserts(settings):
        config.insert_json5(key, value)
    return config


class FifoInbox:
    """A subscription's inbox over a Zenoh FIFO channel (`zenoh.handlers.FifoChannel`): no Python callback per
    sample. Samples wait in the channel in arrival order, and only `drain` (or `get`), on the service's own
    thread, takes them (`try_recv`).

    To wake the service, a second subscriber on the same key fills a one-slot ring channel (Zenoh keeps the
    newest) that a bell thread waits on (`recv`, outside the GIL): it sets `wake`, then waits for the next
    drain, so a burst costs one thread hand-off per drain, not one per sample. A full FIFO makes Zenoh wait
    (back-pressure, what a reliable BLOCK publisher gets anyway) instead of dropping. Drained samples are
    checked as BoundedInbox checks them on arrival: a payload over `max_bytes` is dropped uncopied
    (`oversized`), and past `per_key` samples of one key in one drain the rest are dropped (`inbox_full`), so
    a peer flooding its own key cannot crowd out the others.
    """

    def __init__(self, data: Any, bell: Any, wake: threading.Event | None, max_bytes: int | None,
                 per_key: int | None) -> None:
        self._data, self._bell = data, bell
        self._channel = data.handler
        self._wake = wake
        self.max_bytes = max_bytes
        self.per_key = per_key
        self._lock = threading.Lock()
        self._arrived = threading.Event()  # the bell rang since the last drain
        self._drained = threading.Event()  # a drain ran since the bell last rang
        self.overflow = 0
        self.oversized = 0
        self._ringer = threading.Thread(target=self._ring, args=(bell.handler,), name="zenoh-bell", daemon=True)
        self._ringer.start()

    def _ring(self, bell: Any) -> None:
        while True:
            try:
                bell.recv()
            except zenoh.ZError:  # the channel closed: the subscription was undeclared
                return
            self._drained.clear()  # before the wake: the drain it causes is the one waited for
            self._arrived.set()
            if self._wake is not None:
                self._wake.set()
            self._drained.wait()

    def drain(self, limit: int | None = None) -> list[Sample]:
        self._arrived.clear()
        samples: list[Sample] = []
        per_key: dict[str, int] = {}
        try:
            while limit is None or len(samples) < limit:
                raw = self._channel.try_recv()
                if raw is None:
                    break
                sample = self._admit(raw, per_key)
                if sample is not None:
                    samples.append(sample)
            else:
                if self._wake is not None:  # stopped at the limit: more may wait, so the service comes back
                    self._wake.set()
                self._arrived.set()
        except zenoh.ZError:  # closed while draining
            pass
        self._drained.set()
        return samples

    def _admit(self, raw: Any, per_key: dict[str, int]) -> Sample | None:
        size, key = len(raw.payload), str(raw.key_expr)
        with self._lock:
            if self.max_bytes is not None and size > self.max_bytes:
                self.oversized += 1
                return None
            if self.per_key is not None:
                per_key[key] = per_key.get(key, 0) + 1
                if per_key[key] > self.per_key:
                    self.overflow += 1
                    return None
        return Sample(key, raw.payload.to_bytes())

    def get(self, timeout: float | None = None) -> Sample | None:
        """One sample, waiting up to `timeout` seconds for it (None: no limit)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            taken = self.drain(limit=1)
            if taken:
                return taken[0]
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                return None
            self._arrived.wait(left)

    def take_drops(self) -> dict[RejectReason, int]:
        with self._lock:
            drops: dict[RejectReason, int] = {"inbox_full": self.overflow, "oversized": self.oversized}
            self.overflow = self.oversized = 0
        return {reason: count for reason, count in drops.items() if count}

    def close(self) -> None:
        self._data.undeclare()
        self._bell.undeclare()  # closes the bell's channel: its recv raises and the thread ends
        self._drained.set()
        self._ringer.join(5.0)


@dataclass
class _ZenohSubscription:
    inbox: FifoInbox

    def close(self) -> None:
        self.inbox.close()


@dataclass
class _Undeclare:
    handle: Any

    def close(self) -> None:
        self.handle.undeclare()


class ZenohBus:
    """A Zenoh session. Subscriptions fill FIFO channels that services drain on their own threads."""

    def __init__(self, settings: BusSettings) -> None:
        zenoh.init_log_from_env_or("error")
        self.session = zenoh.open(zenoh_config(settings))
        self._publishers: dict[tuple[str, bool], Any] = {}
        self._owned: list[Closeable] = []
        self._lock = threading.Lock()
        self._closed = False

    def publish(self, key: str, payload: bytes, *, reliable: bool = False) -> None:
        with self._lock:
            publisher = self._publishers.get((key, reliable))
            if publisher is None:
                publisher = self.session.declare_publisher(
                    key,
                    congestion_control=zenoh.CongestionControl.BLOCK if reliable else zenoh.CongestionControl.DROP,
                    reliability=zenoh.Reliability.RELIABLE,
                )
                self._publishers[(key, reliable)] = publisher
        publisher.put(payload)

    def subscribe(self, key: str, *, maxsize: int = DEFAULT_INBOX, wake: threading.Event | None = None,
                  max_bytes: int | None = None, per_key: int | None = None) -> Subscription:
        data = self.session.declare_subscriber(key, zenoh.handlers.FifoChannel(maxsize))
        bell = self.session.declare_subscriber(key, zenoh.handlers.RingChannel(1))
        subscription = _ZenohSubscription(FifoInbox(data, bell, wake, max_bytes, per_key))
        self._owned.append(subscription)
        return subscription

    def serve(self, key: str, provider: Callable[[], bytes | None]) -> Closeable:
        def on_query(query: zenoh.Query) -> None:
            payload = provider()
            if payload is not None:
                query.reply(key, payload)

        return self._own(_Undeclare(self.session.declare_queryable(key, on_query)))

    def query(self, key: str, timeout: float) -> list[bytes]:
        replies = self.session.get(key, timeout=timeout)
        return [reply.ok.payload.to_bytes() for reply in replies if reply.ok is not None]

    def token(self, key: str) -> Closeable:
        return self._own(_Undeclare(self.session.liveliness().declare_token(key)))

    def alive(self, pattern: str) -> list[str]:
        replies = self.session.liveliness().get(pattern, timeout=2.0)
        return sorted(str(reply.ok.key_expr) for reply in replies if reply.ok is not None)

    def watch_alive(self, pattern: str, callback: LivelinessCallback) -> Closeable:
        def on_change(sample: zenoh.Sample) -> None:
            callback(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)

        handle = self.session.liveliness().declare_subscriber(pattern, on_change, history=True)
        return self._own(_Undeclare(handle))

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for handle in reversed(self._owned):
            with contextlib.suppress(zenoh.ZError):
                handle.close()
        for publisher in self._publishers.values():
            with contextlib.suppress(zenoh.ZError):
                publisher.undeclare()
        self.session.close()

    def _own(self, handle: Closeable) -> Closeable:
        self._owned.append(handle)
        return handle


def connect_when_ready(settings: BusSettings, peer_alive: Callable[[], bool], timeout_s: float = 120.0) -> ZenohBus:
    """A client session, retried while the router it connects to is still starting.

    Starting a Python process on a loaded machine can take longer than one connect timeout; this
    gives up only when `peer_alive()` turns false or `timeout_s` has passed.
    """
    deadline = time.monotonic() + timeout_s
    attempt = settings.model_copy(update={"connect_timeout_s": min(settings.connect_timeout_s, 2.0)})
    while True:
        try:
            return ZenohBus(attempt)
        except zenoh.ZError:
            if not peer_alive() or time.monotonic() > deadline:
                raise
