"""Process lifecycle shared by every role: stop on signals or when the parent dies, stats, rejections."""

from __future__ import annotations

import logging
import os
import signal
import socket
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from types import FrameType

from pogrl.core import Bus, Inbox
from pogrl.proto import PROTOCOL_MAJOR, Keys, ProtocolError, RejectReason, Stats, encode
from pogrl.proto.messages import Role

log = logging.getLogger("pogrl")
LOG_EVERY_S = 10.0  # a reason already logged is logged again at most this often


def install_stop_signals(stop: threading.Event) -> None:
    """SIGTERM and SIGINT set `stop` (main thread only)."""

    def handler(signum: int, frame: FrameType | None) -> None:
        stop.set()

    signal.signal(signal.SIGTERM, handler)
    signal.signal(signal.SIGINT, handler)


def watch_parent(parent_pid: int, stop: threading.Event, period_s: float = 0.5) -> threading.Thread:
    """Set `stop` when the launching process is gone, so no service outlives its launcher."""

    def loop() -> None:
        while not stop.wait(period_s):
            if os.getppid() != parent_pid:
                log.warning("parent process %d is gone; stopping", parent_pid)
                stop.set()

    thread = threading.Thread(target=loop, name="parent-watch", daemon=True)
    thread.start()
    return thread


@dataclass
class RejectionLog:
    """Counts rejected messages by reason; logs the first of each reason, then at most one line per reason
    every LOG_EVERY_S with the count since the last line (a flood costs a line, not a line a message)."""

    role: str
    counts: Counter[str] = field(default_factory=Counter)
    _logged: dict[str, tuple[float, int]] = field(default_factory=dict)  # reason -> (when, count then)

    def add(self, error: ProtocolError, count: int = 1) -> None:
        reason = error.reason
        self.counts[reason] += count
        now = time.monotonic()
        if reason not in self._logged:
            log.warning("%s rejected a message (%s); more with this reason are counted, and logged at most "
                        "every %.0f s", self.role, error, LOG_EVERY_S)
            self._logged[reason] = (now, self.counts[reason])
            return
        at, then = self._logged[reason]
        if now - at >= LOG_EVERY_S:
            log.warning("%s rejected %d more messages (%s) in %.0f s; the last: %s", self.role,
                        self.counts[reason] - then, reason, now - at, error)
            self._logged[reason] = (now, self.counts[reason])

    def take_drops(self, *inboxes: Inbox) -> dict[RejectReason, int]:
        """Count what these inboxes dropped on arrival since the last call; the counts by reason."""
        total: Counter[RejectReason] = Counter()
        for inbox in inboxes:
            total.update(inbox.take_drops())
        for reason, count in total.items():
            self.add(ProtocolError(reason, f"{count} messages dropped on arrival"), count)
        return dict(total)


@dataclass
class StatsPublisher:
    bus: Bus
    keys: Keys
    role: Role
    process_id: str
    interval_s: float
    _last: float = 0.0

    def maybe_publish(self, policy_version: int, steps: int, counters: dict[str, float] | None = None,
                      force: bool = False) -> None:
        """Publish when `interval_s` has passed since the last one (`force`: now, e.g. a process's last word)."""
        now = time.time()
        if not force and now - self._last < self.interval_s:
            return
        self._last = now
        stats = Stats(
            v=PROTOCOL_MAJOR,
            run_id=self.keys.run_id,
            role=self.role,
            process_id=self.process_id,
            host=socket.gethostname(),
            pid=os.getpid(),
            time=now,
            policy_version=policy_version,
            steps=steps,
            counters=counters or {},
        )
        self.bus.publish(self.keys.stats(self.role, self.process_id), encode(stats))
