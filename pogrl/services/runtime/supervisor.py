"""Restarts crashed roles (router, scheduler, learner, API, actors) with bounded, growing backoff and a
restart budget."""

from __future__ import annotations

import logging
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from pogrl.services.runtime.processes import Child, ProcessGroup

log = logging.getLogger("pogrl")


@dataclass(frozen=True)
class RestartPolicy:
    max_restarts: int = 5  # per process; past it the process stays down
    backoff_s: float = 0.5  # wait before the first restart, doubled each time
    max_backoff_s: float = 30.0

    def delay(self, done: int) -> float:
        """Seconds to wait before restart number `done + 1`."""
        return min(self.max_backoff_s, self.backoff_s * 2**done)


@dataclass
class ActorSupervisor:
    """Keeps `count` actors running; an actor that exits is started again with its restart number."""

    group: ProcessGroup
    actor_args: Callable[[int, int], list[str]]  # (index, restart) -> CLI arguments
    count: int
    policy: RestartPolicy = RestartPolicy()
    warm: bool = False  # fork from the group's warm interpreter
    restarts: dict[int, int] = field(default_factory=dict)
    _due: dict[int, float] = field(default_factory=dict)
    _children: dict[int, Child] = field(default_factory=dict)

    def start(self) -> None:
        for index in range(self.count):
            self._children[index] = self.group.start(f"actor-{index}", self.actor_args(index, 0), self.warm)

    def poll(self) -> None:
        """Schedule restarts of exited actors and start those whose backoff has passed."""
        now = time.monotonic()
        for index, child in self._children.items():
            code = child.process.poll()
            if code is None or index in self._due:
                continue
            done = self.restarts.get(index, 0)
            if done >= self.policy.max_restarts:
                continue
            delay = self.policy.delay(done)
            log.warning("actor-%d exited with %s; restart %d in %.1f s", index, code, done + 1, delay)
            self._due[index] = now + delay
        for index, at in list(self._due.items()):
            if now >= at:
                del self._due[index]
                self.restarts[index] = self.restarts.get(index, 0) + 1
                self._children[index] = self.group.replace(
                    self._children[index], self.actor_args(index, self.restarts[index]))

    @property
    def all_down(self) -> bool:
        """Every actor has exited and none will be restarted."""
        return bool(self._children) and not self._due and all(
            c.process.poll() is not None and self.restarts.get(i, 0) >= self.policy.max_restarts
            for i, c in self._children.items())


class RoleDownError(RuntimeError):
    """A role exited after its last allowed restart."""

    def __init__(self, role: str) -> None:
        who = "every actor" if role == "actors" else f"the {role}"
        super().__init__(f"{who} crashed past its restart budget")
        self.role = role


@dataclass
class ServiceSupervisor:
    """Keeps one service (router, scheduler, learner, API) running: when it exits it is started again, with
    `args(restart)`, after the same growing backoff and within the same budget as actors."""

    group: ProcessGroup
    name: str
    args: Callable[[int], list[str]]  # restart number -> CLI arguments
    policy: RestartPolicy = RestartPolicy()
    warm: bool = False  # fork from the group's warm interpreter
    restarts: int = 0
    _due: float | None = None
    _child: Child | None = None

    def start(self) -> None:
        self._child = self.group.start(self.name, self.args(0), self.warm)

    def poll(self) -> None:
        """Schedule a restart when the service exited, and start it once its backoff has passed."""
        child = self._child
        if child is None or child.process.poll() is None or self.restarts >= self.policy.max_restarts:
            return
        now = time.monotonic()
        if self._due is None:
            delay = self.policy.delay(self.restarts)
            log.warning("%s exited with %s; restart %d in %.1f s", self.name, child.process.returncode,
                        self.restarts + 1, delay)
            self._due = now + delay
        if now >= self._due:
            self._due = None
            self.restarts += 1
            self._child = self.group.replace(child, self.args(self.restarts))

    @property
    def exited(self) -> bool:
        """The current process has exited (a restart may be due)."""
        return self._child is not None and self._child.process.poll() is not None

    @property
    def running(self) -> bool:
        return self._child is not None and self._child.process.poll() is None

    @property
    def down(self) -> bool:
        """The service has exited and will not be restarted."""
        return self.exited and self._due is None and self.restarts >= self.policy.max_restarts

    def wait(self, timeout: float) -> bool:
        """Wait up to `timeout` s for the current process to exit; whether it has."""
        if self._child is None:
            return True
        try:
            self._child.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return False
        return True


@dataclass
class RunRoles:
    """The supervised roles of a run on one machine, polled together (the router first: the rest talk
    through it). A restarted router listens on the same endpoint and the clients reconnect by themselves."""

    router: ServiceSupervisor
    scheduler: ServiceSupervisor
    learner: ServiceSupervisor
    actors: ActorSupervisor
    api: ServiceSupervisor | None = None
    _api_down_told: bool = False

    def poll(self) -> None:
        """Restart what exited; RoleDownError for a role the run cannot go on without that stays down."""
        for service in self.services:
            service.poll()
            if service.down and service is not self.api:
                raise RoleDownError(service.name)
        if self.api is not None and self.api.down and not self._api_down_told:
            log.warning("the API crashed past its restart budget; training goes on without it")
            self._api_down_told = True
        self.actors.poll()
        if self.actors.all_down:
            raise RoleDownError("actors")

    @property
    def services(self) -> list[ServiceSupervisor]:
        return [self.router, self.scheduler, self.learner, *([self.api] if self.api is not None else [])]

    def restarts(self) -> dict[str, int]:
        """Restarts so far, by role (the actors' summed)."""
        counts = {service.name: service.restarts for service in self.services}
        counts["actors"] = sum(self.actors.restarts.values())
        return counts
