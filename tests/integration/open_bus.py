"""A run started role by role on an open bus (no credentials), with a test's own client session on it:
what a peer that reaches a router without security can do."""

from __future__ import annotations

import socket
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from pogrl.core import Subscription
from pogrl.services.bus.zenoh_bus import ZenohBus, connect_when_ready
from pogrl.services.config.settings import BusSettings
from tests.integration.processes import stop_all


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def role(*args: str) -> list[str]:
    return [sys.executable, "-m", "pogrl.cli.main", *args]


@dataclass
class OpenRun:
    bus: ZenohBus  # the test's client session on the run's router
    run_dir: Path
    procs: list[subprocess.Popen[bytes]]  # router, scheduler, learner, actor-0
    subscriptions: dict[str, Subscription]  # the test's, by key


@contextmanager
def open_run(tmp_path: Path, config: dict[str, Any], subscribe: tuple[str, ...] = ()) -> Iterator[OpenRun]:
    """Router, scheduler, learner and one actor of `config` as processes; `subscribe`: keys the test's
    session subscribes to before the roles start (so it misses none of their messages). Stops them all."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    config_path = tmp_path / "run.yaml"
    config_path.write_text(yaml.safe_dump(config))
    run_dir = tmp_path / "run"
    common = ["--config", str(config_path), "--connect", endpoint]
    procs = [subprocess.Popen(role("router", "--listen", endpoint), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    bus = connect_when_ready(BusSettings(mode="client", connect=[endpoint]), lambda: procs[0].poll() is None)
    try:
        subscriptions = {key: bus.subscribe(key, maxsize=100_000) for key in subscribe}
        for args in (["scheduler"], ["learner", "--run-dir", str(run_dir)], ["actor", "--index", "0"]):
            procs.append(subprocess.Popen(role(*args, *common), stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL))
        yield OpenRun(bus, run_dir, procs, subscriptions)
    finally:
        bus.close()
        stop_all(procs)
