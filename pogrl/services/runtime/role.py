"""Running one role as its own process: logging, stop signals, the parent watch, one Zenoh session."""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

from pogrl.core import Bus
from pogrl.services.config.settings import BusSettings, RunConfig
from pogrl.services.runtime.worker import install_stop_signals, watch_parent


def bus_settings_for(config: RunConfig, connect: list[str] | None, user: str | None = None) -> BusSettings:
    """The run's bus settings; `--connect` endpoints make the session a client of them. `user`: the bus user
    of this process's role (its credential; $POGRL_BUS_USER still wins)."""
    settings = config.bus.model_copy(update={"security": config.bus.security.as_user(user)})
    if not connect:
        return settings
    return settings.model_copy(update={"connect": connect, "mode": "client"})


def serve_role(settings: BusSettings, parent_pid: int | None, body: Callable[[Bus, threading.Event], None]) -> None:
    """Open the session, run `body(bus, stop)` until a signal or the parent's exit sets `stop`, close."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s")
    stop = threading.Event()
    install_stop_signals(stop)
    if parent_pid:
        watch_parent(parent_pid, stop)
    bus = open_bus(settings, parent_pid, stop)
    try:
        body(bus, stop)
    finally:
        bus.close()


def open_bus(settings: BusSettings, parent_pid: int | None, stop: threading.Event) -> Bus:
    """The role's session. A role a local launcher started (`parent_pid`) is spawned while the launcher's router
    is still starting, so its session is retried until it connects, `stop` is set (the launcher is gone) or
    connect_when_ready's deadline passes; any other role connects once, as configured."""
    from pogrl.services.bus.zenoh_bus import ZenohBus, connect_when_ready

    if not parent_pid:
        return ZenohBus(settings)
    return connect_when_ready(settings, lambda: not stop.is_set())
