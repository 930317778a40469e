"""A Zenoh router process: the rendezvous of every session of a run."""

from __future__ import annotations

import threading

from pogrl.services.bus_security import BusSecurity
from pogrl.services.settings import BusSettings
from pogrl.services.zenoh_bus import ZenohBus


def run_router(listen: list[str], stop: threading.Event, security: BusSecurity | None = None) -> None:
    bus = ZenohBus(BusSettings(mode="router", listen=listen, security=security or BusSecurity()))
    try:
        stop.wait()
    finally:
        bus.close()
