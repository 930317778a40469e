"""Fixtures: a live API on an in-memory bus, bound to 127.0.0.1 on an ephemeral port."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import RunConfig, build_config
from pogrl.services.roles.api.server import ApiService
from pogrl.services.roles.api.settings import ApiSettings

TOKEN = "s3cr3t-t0ken-for-tests-0123456789"


@pytest.fixture
def config() -> RunConfig:
    return build_config({"run_id": "run", "task": "cartpole", "obs": "guided", "steps": 8192, "n_mix": 4096})


@pytest.fixture
def hub() -> MemoryHub:
    return MemoryHub()


@pytest.fixture
def api(hub: MemoryHub, config: RunConfig) -> Iterator[tuple[ApiService, str]]:
    bus = MemoryBus(hub)
    service = ApiService(bus, config, ApiSettings(port=0, timeline_interval_s=0.01), token=TOKEN)
    url = service.start()
    try:
        yield service, url
    finally:
        service.stop()
        bus.close()
