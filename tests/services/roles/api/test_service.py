"""The API as a live service on 127.0.0.1: fed by a bus, commanding a real scheduler."""

from __future__ import annotations

import threading

import httpx

from pogrl.proto import Command, Decoder, Keys
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import build_config
from pogrl.services.roles.api.server import ApiService
from pogrl.services.roles.api.settings import ApiSettings
from pogrl.services.roles.scheduler_service import SchedulerService

from .conftest import TOKEN
from .synthetic import SyntheticRun, wait_until

AUTH = {"Authorization": f"Bearer {TOKEN}"}


def test_status_follows_the_bus_and_actors_come_and_go(api: tuple[ApiService, str], hub: MemoryHub) -> None:
    _, url = api
    bus = MemoryBus(hub)
    run = SyntheticRun(bus, actors=2)
    run.join_actors()
    run.step()
    with httpx.Client(base_url=url, timeout=5) as client:
        wait_until(lambda: client.get("/api/v1/status").json()["iteration"] == 1, what="iteration 1")
        assert client.get("/readyz").json()["scheduler_seen"] is True
        run.leave(0)
        wait_until(lambda: [a["alive"] for a in client.get("/api/v1/status").json()["actors"]] == [False, True],
                   what="actor-0 gone")
        run.step()
        wait_until(lambda: client.get("/api/v1/metrics", params={"since": 1}).json()["records"] != [],
                   what="a second record")
    run.close()
    bus.close()


def test_control_reaches_the_bus(api: tuple[ApiService, str], hub: MemoryHub) -> None:
    _, url = api
    bus = MemoryBus(hub)
    commands = bus.subscribe(Keys("run").command)
    response = httpx.post(f"{url}/api/v1/control", json={"command": "set_schedule", "n_mix": 1234}, headers=AUTH)
    assert response.status_code == 202
    sample = commands.inbox.get(timeout=5)
    assert sample is not None
    command = Decoder(Command).decode(sample.payload, "run")
    assert (command.command, command.args, command.issued_by) == ("set_schedule", {"n_mix": 1234}, "api")
    wait_until(lambda: httpx.get(f"{url}/api/v1/status").json()["n_mix"] == 1234, what="the N_MIX mark moved")
    bus.close()


def test_pause_and_resume_through_the_scheduler(hub: MemoryHub) -> None:
    config = build_config({"run_id": "run", "steps": 8192, "mixing_interval_s": 0.05})
    stop = threading.Event()
    scheduler_bus, api_bus = MemoryBus(hub), MemoryBus(hub)
    thread = threading.Thread(target=SchedulerService(scheduler_bus, config).run, args=(stop,))
    service = ApiService(api_bus, config, ApiSettings(port=0), token=TOKEN)
    thread.start()
    url = service.start()
    try:
        with httpx.Client(base_url=url, timeout=5, headers=AUTH) as client:
            wait_until(lambda: client.get("/api/v1/status").json()["phase"] == "waiting", what="the scheduler")
            assert client.post("/api/v1/control", json={"command": "pause"}).status_code == 202
            wait_until(lambda: client.get("/api/v1/status").json()["paused"] is True, what="paused")
            assert client.post("/api/v1/control", json={"command": "resume"}).status_code == 202
            wait_until(lambda: client.get("/api/v1/status").json()["paused"] is False, what="resumed")
            assert client.post("/api/v1/control", json={"command": "stop"}).status_code == 202
            thread.join(timeout=10)
            assert not thread.is_alive()
    finally:
        stop.set()
        thread.join()
        service.stop()
        scheduler_bus.close()
        api_bus.close()
