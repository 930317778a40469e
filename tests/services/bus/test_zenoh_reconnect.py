"""A router killed and started again on the same endpoint: client sessions reconnect by themselves, with
their subscriptions, queryables and liveliness tokens (a real router process on loopback)."""

from __future__ import annotations

import signal
import subprocess
import threading
from collections.abc import Callable, Iterator

import pytest
import zenoh

from pogrl.services.bus.zenoh_bus import ZenohBus
from pogrl.services.config.settings import BusSettings
from tests.integration.processes import pogrl_command, wait_for

DEADLINE_S = 60.0  # a router process starts in seconds on a busy machine
KEY, TOKEN, QUERIED = "test/reconnect/data", "test/reconnect/alive/b", "test/reconnect/weights"


def start_router(endpoint: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen(pogrl_command("router", "--listen", endpoint), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


@pytest.fixture
def router(free_port: Callable[[], int]) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    routers = [start_router(endpoint)]
    yield endpoint, routers
    for process in routers:
        if process.poll() is None:
            process.send_signal(signal.SIGTERM)
            process.wait(timeout=30)


def delivered(publisher: ZenohBus, inbox_drain: Callable[[], list[object]]) -> bool:
    publisher.publish(KEY, b"probe", reliable=True)
    return bool(inbox_drain())


def test_clients_reconnect_to_a_restarted_router_with_their_declarations(
        router: tuple[str, list[subprocess.Popen[bytes]]]) -> None:
    endpoint, routers = router
    settings = BusSettings(mode="client", connect=[endpoint])
    a = b = None
    try:
        wait_for(lambda: _listening(settings), DEADLINE_S, "the router to listen", routers[0])
        a, b = ZenohBus(settings), ZenohBus(settings)
        subscription = a.subscribe(KEY)
        changes: list[tuple[str, bool]] = []
        lock = threading.Lock()

        def on_change(key: str, alive: bool) -> None:
            with lock:
                changes.append((key, alive))

        a.watch_alive("test/reconnect/alive/*", on_change)
        b.token(TOKEN)
        b.serve(QUERIED, lambda: b"current")
        drain = subscription.inbox.drain
        wait_for(lambda: delivered(b, drain), DEADLINE_S, "a delivery before the crash")
        wait_for(lambda: (TOKEN, True) in changes, DEADLINE_S, "the token")

        routers[0].send_signal(signal.SIGKILL)
        routers[0].wait(timeout=30)
        wait_for(lambda: (TOKEN, False) in changes, DEADLINE_S, "the token to vanish with the router")
        drain()
        assert not delivered(b, drain)  # nothing routes while the router is down

        routers.append(start_router(endpoint))
        wait_for(lambda: delivered(b, drain), DEADLINE_S, "a delivery through the restarted router", routers[1])
        wait_for(lambda: changes[-1] == (TOKEN, True), DEADLINE_S, "the token to be declared again")
        assert a.query(QUERIED, 5.0) == [b"current"]  # the queryable is back too
        assert a.alive("test/reconnect/alive/*") == [TOKEN]
    finally:
        for bus in (a, b):
            if bus is not None:
                bus.close()


def _listening(settings: BusSettings) -> bool:
    """Whether a session opens (and is closed at once): the router accepts connections."""
    try:
        bus = ZenohBus(settings.model_copy(update={"connect_timeout_s": 1.0}))
    except zenoh.ZError:
        return False
    bus.close()
    return True
