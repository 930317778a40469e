"""The bus side of the API: subscriptions whose inboxes are drained on one thread into the aggregator."""

from __future__ import annotations

import queue
import threading
import time

from pogrl.core import Bus, Closeable, Subscription
from pogrl.proto import Keys
from pogrl.proto.codec import CONTROL_MAX_BYTES
from pogrl.services.roles.api.aggregator import StatusAggregator


class BusFeed:
    """Owns the aggregator's lock; callbacks only enqueue, `run` applies on the feed's own thread."""

    def __init__(self, bus: Bus, aggregator: StatusAggregator) -> None:
        self.bus = bus
        self.aggregator = aggregator
        self.lock = threading.Lock()
        self.ready = threading.Event()
        self._wake = threading.Event()
        self._alive: queue.SimpleQueue[tuple[str, bool]] = queue.SimpleQueue()
        self._handles: list[Subscription | Closeable] = []
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    def _subscribe(self) -> list[Subscription]:
        keys = Keys(self.aggregator.config.run_id)
        patterns = [keys.mixing, keys.report, keys.all_stats, keys.command, keys.learner_metrics]
        subscriptions = [self.bus.subscribe(p, maxsize=10_000, wake=self._wake, max_bytes=CONTROL_MAX_BYTES)
                         for p in patterns]
        self._handles += subscriptions
        self._handles.append(self.bus.watch_alive(keys.all_alive("actor"), self._on_alive))
        return subscriptions

    def _on_alive(self, key: str, alive: bool) -> None:  # on the bus's thread: enqueue only
        self._alive.put((key, alive))
        self._wake.set()

    def run(self, stop: threading.Event, poll_s: float = 0.5) -> None:
        subscriptions = self._subscribe()
        self.ready.set()
        try:
            while not stop.is_set():
                self._wake.wait(poll_s)
                self._wake.clear()
                self.drain(subscriptions)
        finally:
            self.ready.clear()
            for handle in reversed(self._handles):
                handle.close()
            self._handles.clear()

    def drain(self, subscriptions: list[Subscription]) -> None:
        now = time.time()
        with self.lock:
            while True:
                try:
                    key, alive = self._alive.get_nowait()
                except queue.Empty:
                    break
                self.aggregator.on_alive(key, alive)
            for subscription in subscriptions:
                for sample in subscription.inbox.drain():
                    self.aggregator.on_sample(sample.key, sample.payload, now)
                self.aggregator.rejections.update(subscription.inbox.take_drops())

    def start(self) -> None:
        """Run on a thread of its own until `stop()`."""
        self._stop.clear()
        self._thread = threading.Thread(target=self.run, args=(self._stop,), name="api-feed", daemon=True)
        self._thread.start()
        self.ready.wait(5.0)

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
