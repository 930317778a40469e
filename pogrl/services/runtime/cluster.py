"""`pogrl cluster`: the compose topology (pogrl/services/runtime/topology.py) as local processes, the actor index
of a replica, and the per-role health checks the container images run."""

from __future__ import annotations

import os
import re
import socket
import threading
import time
import urllib.request
import zlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from pogrl.proto import Keys
from pogrl.services.config.settings import RunConfig
from pogrl.services.runtime.processes import ProcessGroup
from pogrl.services.runtime.topology import CORE, ENVIRONMENT, Placement, Service, services

if TYPE_CHECKING:
    from pogrl.services.bus.zenoh_bus import ZenohBus as ZenohBusType

INDEX_ENV = "POGRL_ACTOR_INDEX"
ATTACH_S = 120.0  # how long `cluster up` waits for the router to accept a session
ATTACH_TRY_S = 2.0
POLL_S = 0.2
_TRAILING_NUMBER = re.compile(r"-(\d+)$")


class ClusterError(RuntimeError):
    """A core service died, or the cluster could not start."""


def actor_index(environ: Mapping[str, str] | None = None, hostname: str | None = None,
                reverse_name: Callable[[], str | None] | None = None) -> int:
    """The index of this actor replica, in order of preference:
    1. $POGRL_ACTOR_INDEX;
    2. the compose replica number (Docker's DNS names container IP `PROJECT-actor-N.NETWORK`): N - 1;
    3. a host name ending in -N (a StatefulSet pod `actor-3`): N;
    4. otherwise (a Deployment pod `actor-5d8c7-x2k7p`) a stable hash of the host name, below 1,000,000.
    The index names the actor (actor-INDEX) and seeds it, so replicas must differ: 1-3 are exact, 4 is
    distinct with high probability."""
    env = os.environ if environ is None else environ
    if env.get(INDEX_ENV, "").strip():
        return int(env[INDEX_ENV])
    host = hostname if hostname is not None else socket.gethostname()
    name = (reverse_name or _reverse_name)()
    if name:
        match = _TRAILING_NUMBER.search(name.split(".")[0])
        if match and "-actor-" in name.split(".")[0]:
            return int(match.group(1)) - 1
    match = _TRAILING_NUMBER.search(host)
    if match:
        return int(match.group(1))
    return zlib.crc32(host.encode()) % 1_000_000


def _reverse_name() -> str | None:
    try:
        address = socket.gethostbyname(socket.gethostname())
        return socket.gethostbyaddr(address)[0]
    except OSError:
        return None


@dataclass(frozen=True)
class HealthTarget:
    """What a health check looks at, parsed from a service's command line."""

    role: str
    config: Path | None
    connect: list[str]
    listen: list[str]
    index: int | None
    api_port: int


def parse_command(args: list[str]) -> HealthTarget:
    """The role and options of `pogrl ROLE ...` (the command a container runs)."""
    if not args:
        raise ValueError("empty command")
    role, options = args[0], args[1:]
    values: dict[str, list[str]] = {}
    i = 0
    while i < len(options):
        key = options[i]
        if key.startswith("--") and "=" in key:
            name, value = key[2:].split("=", 1)
            values.setdefault(name, []).append(value)
        elif key.startswith("--") and i + 1 < len(options) and not options[i + 1].startswith("--"):
            values.setdefault(key[2:], []).append(options[i + 1])
            i += 1
        elif key.startswith("--"):
            values.setdefault(key[2:], []).append("")
        i += 1
    config = values.get("config", [None])[0]
    index = values.get("index", [None])[0]
    return HealthTarget(role, Path(config) if config else None, values.get("connect", []), values.get("listen", []),
                        int(index) if index else None, int(values.get("api-port", ["8000"])[0]))


def _dial(endpoint: str) -> str:
    """A listen endpoint as a local client dials it (0.0.0.0 / [::] -> loopback)."""
    return re.sub(r"^(\w+(?:-\w+)?)/(0\.0\.0\.0|\[::\]):", r"\1/127.0.0.1:", endpoint)


def check_health(target: HealthTarget, timeout_s: float = 5.0) -> str:
    """Raise ClusterError unless the service is healthy; return what was seen.
    - api: GET /healthz on its port answers 200;
    - router: a Zenoh client session to its listen endpoint opens (with the run's bus security);
    - scheduler, learner, actor: its liveliness token pogrl/RUN/alive/ROLE/ID is visible through the router,
      which the service declares once it is attached and running, and which vanishes when it dies."""
    if target.role == "api":
        url = f"http://127.0.0.1:{target.api_port}/healthz"
        try:
            with urllib.request.urlopen(url, timeout=timeout_s) as response:
                if response.status == 200:
                    return f"{url} answered 200"
        except OSError as error:
            raise ClusterError(f"{url}: {error}") from error
        raise ClusterError(f"{url} did not answer 200")
    from pogrl.services.bus.zenoh_bus import ZenohBus
    from pogrl.services.config.settings import load_config

    config = load_config(target.config)
    if target.role == "router":
        endpoints = [_dial(e) for e in target.listen] or config.bus.listen
    else:
        endpoints = target.connect or config.bus.connect
    settings = config.bus.model_copy(update={"mode": "client", "connect": endpoints, "listen": [],
                                             "connect_timeout_s": timeout_s})
    try:
        bus = ZenohBus(settings)
    except Exception as error:  # zenoh.ZError: the router does not accept a session
        raise ClusterError(f"cannot open a session to {', '.join(endpoints)}: {error}") from error
    try:
        if target.role == "router":
            return f"router at {', '.join(endpoints)} accepted a session"
        keys = Keys(config.run_id)
        process_id = {"actor": f"actor-{target.index if target.index is not None else 0}"}.get(target.role,
                                                                                              target.role)
        key = keys.alive(target.role, process_id)  # type: ignore[arg-type]
        if key in bus.alive(key):
            return f"{key} is alive"
        raise ClusterError(f"no liveliness token {key}")
    finally:
        bus.close()


@dataclass
class Cluster:
    """`pogrl cluster up`: the topology's services as child processes (ProcessGroup), until stopped."""

    config: RunConfig
    placement: Placement
    actors: int
    log_dir: Path
    api: bool = True
    only: tuple[str, ...] | None = None

    def services(self) -> list[Service]:
        return services(self.placement, self.actors, api=self.api, only=self.only)

    def run(self, stop: threading.Event, exit_when_done: bool = False,
            on_started: Callable[[list[Service]], None] | None = None) -> None:
        """Start every service; return when `stop` is set, when (with exit_when_done) the learner reports
        the run done (then a stop command goes to every service), or when every local child has exited.
        ClusterError when a core service exits first. Every child is stopped before this returns."""
        from pogrl.services.runtime.launcher import Watch, send_stop

        chosen = self.services()
        for service in chosen:  # ProcessGroup sets these too; the topology's list is the contract
            os.environ.update(service.environment)
        group = ProcessGroup(self.log_dir)
        keys = Keys(self.config.run_id)
        try:
            rest = chosen
            if chosen and chosen[0].role == "router":
                group.start(chosen[0].name, list(chosen[0].args))
                rest = chosen[1:]
            bus = self._attach(group, stop)
            try:
                watch = Watch(bus, keys)
                for service in rest:
                    group.start(service.name, list(service.args))
                if on_started is not None:
                    on_started(chosen)
                while not stop.is_set():
                    watch.poll(POLL_S)
                    if exit_when_done and watch.done:
                        send_stop(bus, keys)
                        return
                    exited = group.exited()
                    dead = [c.name for c in exited if c.name in CORE]
                    if dead and not watch.done:
                        raise ClusterError(f"{', '.join(dead)} exited early; see {group.log_dir}")
                    if len(exited) == len(group.children):
                        return
            finally:
                bus.close()
        finally:
            group.stop_all()

    def _attach(self, group: ProcessGroup, stop: threading.Event) -> ZenohBusType:
        """A session to the router, retried while the router starts (its process needs seconds to import)."""
        from pogrl.services.bus.zenoh_bus import ZenohBus

        settings = self.config.bus.model_copy(update={"mode": "client", "connect": [self.placement.connect],
                                                      "listen": [], "connect_timeout_s": ATTACH_TRY_S})
        deadline = time.monotonic() + ATTACH_S
        while True:
            try:
                return ZenohBus(settings)
            except Exception as error:  # zenoh.ZError: nobody accepts a session there yet
                if group.exited() or stop.is_set() or time.monotonic() > deadline:
                    raise ClusterError(f"cannot attach to the router at {self.placement.connect}: {error}") from error


__all__ = ["ENVIRONMENT", "Cluster", "ClusterError", "actor_index", "check_health", "parse_command"]
