"""The bounded inbox every subscription fills, and the in-memory bus (the Bus protocol is in pogrl/core.py)."""

from __future__ import annotations

import queue
import threading
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

from pogrl.core import Closeable, LivelinessCallback, Sample, Subscription
from pogrl.proto import RejectReason

DEFAULT_INBOX = 1024  # samples a subscription holds before it drops new ones (counted)


class BoundedInbox:
    """A bounded queue filled from the bus's threads and drained on the service's own thread.

    Never blocks the producer: a payload over `max_bytes` (checked before the bus copies it) or one
    arriving while the queue is full is dropped and counted, under `oversized` and `overflow`. With
    `per_key`, no one key holds more than that many of the queued samples, so a peer flooding its own key
    (all a router's access control lets an actor put to) cannot crowd out the others.
    """

    def __init__(self, maxsize: int = DEFAULT_INBOX, wake: threading.Event | None = None,
                 max_bytes: int | None = None, per_key: int | None = None) -> None:
        self._queue: queue.Queue[Sample] = queue.Queue(maxsize)
        self._wake = wake
        self.max_bytes = max_bytes
        self.per_key = per_key
        self._queued: Counter[str] = Counter()  # per_key: samples queued now, by key
        self._lock = threading.Lock()
        self.overflow = 0
        self.oversized = 0

    def admits(self, size: int, key: str | None = None) -> bool:
        """Whether a payload of `size` bytes on `key` would be queued now; counts it as dropped when not."""
        with self._lock:
            if self.max_bytes is not None and size > self.max_bytes:
                self.oversized += 1
                return False
            crowded = self.per_key is not None and key is not None and self._queued[key] >= self.per_key
            if crowded or self._queue.full():
                self.overflow += 1
                return False
        return True

    def put(self, sample: Sample) -> None:
        if self.admits(len(sample.payload), sample.key):
            with self._lock:
                try:
                    self._queue.put_nowait(sample)
                    if self.per_key is not None:
                        self._queued[sample.key] += 1
                except queue.Full:
                    self.overflow += 1
        if self._wake is not None:
            self._wake.set()

    def take_drops(self) -> dict[RejectReason, int]:
        """Drops since the last call, by rejection reason (inbox_full, oversized), and reset them."""
        with self._lock:
            drops: dict[RejectReason, int] = {"inbox_full": self.overflow, "oversized": self.oversized}
            self.overflow = self.oversized = 0
        return {reason: count for reason, count in drops.items() if count}

    def _taken(self, sample: Sample) -> Sample:
        if self.per_key is not None:
            with self._lock:
                self._queued[sample.key] -= 1
                if not self._queued[sample.key]:
                    del self._queued[sample.key]
        return sample

    def get(self, timeout: float | None = None) -> Sample | None:
        try:
            return self._taken(self._queue.get(timeout=timeout))
        except queue.Empty:
            return None

    def drain(self, limit: int | None = None) -> list[Sample]:
        samples: list[Sample] = []
        while limit is None or len(samples) < limit:
            try:
                samples.append(self._taken(self._queue.get_nowait()))
            except queue.Empty:
                break
        return samples


@lru_cache(maxsize=4096)  # a bus matches the same few (pattern, key) pairs for every message
def key_matches(pattern: str, key: str) -> bool:
    """Zenoh key-expression matching for `*` (one chunk) and `**` (any number of chunks)."""
    return _match(pattern.split("/"), key.split("/"))


def _match(pattern: list[str], key: list[str]) -> bool:
    if not pattern:
        return not key
    head, rest = pattern[0], pattern[1:]
    if head == "**":
        return any(_match(rest, key[i:]) for i in range(len(key) + 1))
    if not key:
        return False
    return (head == "*" or head == key[0]) and _match(rest, key[1:])


@dataclass
class _MemorySubscription:
    hub: MemoryHub
    pattern: str
    inbox: BoundedInbox

    def close(self) -> None:
        self.hub.remove(self)


@dataclass
class _Handle:
    on_close: Callable[[], None]

    def close(self) -> None:
        self.on_close()


@dataclass
class MemoryHub:
    """The shared medium of in-memory buses: what a router is to Zenoh sessions."""

    lock: threading.RLock = field(default_factory=threading.RLock)
    subscriptions: list[_MemorySubscription] = field(default_factory=list)
    queryables: dict[int, tuple[str, Callable[[], bytes | None]]] = field(default_factory=dict)
    tokens: dict[int, str] = field(default_factory=dict)
    watchers: dict[int, tuple[str, LivelinessCallback]] = field(default_factory=dict)
    _next_id: int = 0

    def new_id(self) -> int:
        with self.lock:
            self._next_id += 1
            return self._next_id

    def remove(self, subscription: _MemorySubscription) -> None:
        with self.lock:
            if subscription in self.subscriptions:
                self.subscriptions.remove(subscription)

    def notify(self, key: str, alive: bool) -> None:
        with self.lock:
            watchers = [cb for pattern, cb in self.watchers.values() if key_matches(pattern, key)]
        for callback in watchers:
            callback(key, alive)


class MemoryBus:
    """An in-process bus on a shared MemoryHub, for tests and single-process runs."""

    def __init__(self, hub: MemoryHub) -> None:
        self.hub = hub
        self._owned: list[Closeable] = []

    def publish(self, key: str, payload: bytes, *, reliable: bool = False) -> None:
        with self.hub.lock:
            targets = [s for s in self.hub.subscriptions if key_matches(s.pattern, key)]
        for subscription in targets:
            subscription.inbox.put(Sample(key, payload))

    def subscribe(self, key: str, *, maxsize: int = DEFAULT_INBOX, wake: threading.Event | None = None,
                  max_bytes: int | None = None, per_key: int | None = None) -> Subscription:
        subscription = _MemorySubscription(self.hub, key, BoundedInbox(maxsize, wake, max_bytes, per_key))
        with self.hub.lock:
            self.hub.subscriptions.append(subscription)
        self._owned.append(subscription)
        return subscription

    def serve(self, key: str, provider: Callable[[], bytes | None]) -> Closeable:
        ident = self.hub.new_id()
        with self.hub.lock:
            self.hub.queryables[ident] = (key, provider)
        return self._own(_Handle(lambda: self._pop(self.hub.queryables, ident)))

    def query(self, key: str, timeout: float) -> list[bytes]:
        with self.hub.lock:
            providers = [p for pattern, p in self.hub.queryables.values() if key_matches(pattern, key)]
        return [reply for reply in (p() for p in providers) if reply is not None]

    def token(self, key: str) -> Closeable:
        ident = self.hub.new_id()
        with self.hub.lock:
            self.hub.tokens[ident] = key
        self.hub.notify(key, True)

        def release() -> None:
            with self.hub.lock:
                present = self.hub.tokens.pop(ident, None) is not None
            if present:
                self.hub.notify(key, False)

        return self._own(_Handle(release))

    def alive(self, pattern: str) -> list[str]:
        with self.hub.lock:
            return sorted(k for k in self.hub.tokens.values() if key_matches(pattern, k))

    def watch_alive(self, pattern: str, callback: LivelinessCallback) -> Closeable:
        ident = self.hub.new_id()
        with self.hub.lock:
            self.hub.watchers[ident] = (pattern, callback)
            present = [k for k in self.hub.tokens.values() if key_matches(pattern, k)]
        for key in present:
            callback(key, True)
        return self._own(_Handle(lambda: self._pop(self.hub.watchers, ident)))

    def close(self) -> None:
        for handle in reversed(self._owned):
            handle.close()
        self._owned.clear()

    def _own(self, handle: Closeable) -> Closeable:
        self._owned.append(handle)
        return handle

    def _pop(self, table: dict[int, Any], ident: int) -> None:
        with self.hub.lock:
            table.pop(ident, None)
