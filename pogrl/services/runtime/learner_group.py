"""A data-parallel learner group as one supervised role: N rank processes that live and restart together.

A crashed rank restarts the whole group: its peers are blocked in (or about to enter) a collective with
it, so the survivors are stopped and all N start again, from rank 0's last checkpoint (which holds every
rank's ledger), on a fresh TCP-store port, after the same growing backoff and within the same restart
budget as a lone learner.
"""

from __future__ import annotations

import logging
import signal
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from pogrl.proto.assignment import learner_id
from pogrl.services.runtime.processes import Child
from pogrl.services.runtime.supervisor import ServiceSupervisor

log = logging.getLogger("pogrl")
PEER_GRACE_S = 10.0  # how long a surviving rank may take to exit on SIGTERM before it is killed


def rank_name(rank: int) -> str:
    """A rank's process (and log file) name: rank 0 is `learner`, as a lone learner is."""
    return learner_id(rank)


def is_rank_name(name: str) -> bool:
    return name == "learner" or name.startswith("learner-")


@dataclass
class LearnerGroupSupervisor(ServiceSupervisor):
    """`world` learner ranks started with `rank_args(rank, restart, port)`; `port()` picks the TCP store's port
    of each start. `exited`: some rank has exited; `running`: every rank runs."""

    world: int = 2
    rank_args: Callable[[int, int, int], list[str]] | None = None
    port: Callable[[], int] | None = None
    _ranks: list[Child] = field(default_factory=list)

    def start(self) -> None:
        args, port = self._factories()
        store = port()
        self._ranks = [self.group.start(rank_name(r), args(r, 0, store), self.warm) for r in range(self.world)]
        self._child = self._ranks[0]

    def poll(self) -> None:
        if not self.exited or self.restarts >= self.policy.max_restarts:
            return
        now = time.monotonic()
        if self._due is None:
            codes = {c.name: c.process.poll() for c in self._ranks}
            delay = self.policy.delay(self.restarts)
            log.warning("learner group: a rank exited %s; the group restarts (%d) in %.1f s", codes,
                        self.restarts + 1, delay)
            self._stop_ranks()
            self._due = now + delay
        if now >= self._due:
            self._due = None
            self.restarts += 1
            args, port = self._factories()
            store = port()
            self._ranks = [self.group.replace(c, args(r, self.restarts, store)) for r, c in enumerate(self._ranks)]
            self._child = self._ranks[0]

    @property
    def exited(self) -> bool:
        return any(c.process.poll() is not None for c in self._ranks)

    @property
    def running(self) -> bool:
        return bool(self._ranks) and all(c.process.poll() is None for c in self._ranks)

    def wait(self, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        for child in self._ranks:
            try:
                child.process.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                return False
        return True

    def _stop_ranks(self) -> None:
        live = [c for c in self._ranks if c.process.poll() is None]
        for child in live:
            child.process.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + PEER_GRACE_S
        for child in live:
            try:
                child.process.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                child.process.kill()
                child.process.wait()

    def _factories(self) -> tuple[Callable[[int, int, int], list[str]], Callable[[], int]]:
        if self.rank_args is None or self.port is None:
            raise ValueError("a learner group needs rank_args and port")
        return self.rank_args, self.port
