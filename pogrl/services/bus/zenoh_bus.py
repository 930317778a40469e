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
from pogrl.services.bus.memory import DEFAULT_INBOX, BoundedInbox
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


@dataclass
class _ZenohSubscription:
    handle: Any
    inbox: BoundedInbox

    def close(self) -> None:
        self.handle.undeclare()


@dataclass
class _Undeclare:
    handle: Any

    def close(self) -> None:
        self.handle.undeclare()


class ZenohBus:
    """A Zenoh session. Callbacks only hand samples to an inbox; services work on their own threads."""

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
        inbox = BoundedInbox(maxsize, wake, max_bytes, per_key)

        def on_sample(sample: zenoh.Sample) -> None:
            key = str(sample.key_expr)
            if inbox.admits(len(sample.payload), key):  # before the copy: an oversized or flooding payload costs none
                inbox.put(Sample(key, sample.payload.to_bytes()))
            elif wake is not None:
                wake.set()

        subscription = _ZenohSubscription(self.session.declare_subscriber(key, on_sample), inbox)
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
