"""The status API of a live `pogrl train` over real processes: fields, metrics, token, pause and resume."""

from __future__ import annotations

import os
import secrets
import socket
import subprocess
import time
from pathlib import Path
from typing import Any

import httpx

from tests.integration.processes import alive, descendants_of, interrupt, pogrl_command, wait_for

STATUS_FIELDS = {
    "run_id", "task", "algo", "obs", "phase", "global_samples", "target_samples", "iteration", "policy_version",
    "p_partial", "env_steps_per_s", "updates_per_s", "return_last40", "return_last40_by_view", "rejected",
    "dropped", "duplicates", "actors",
}
ACTOR_FIELDS = {"id", "host", "pid", "alive", "last_seen", "policy_version", "steps", "restarts"}


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def test_status_metrics_and_control_of_a_live_run(tmp_path: Path) -> None:
    port, token = free_port(), secrets.token_urlsafe(24)
    url = f"http://127.0.0.1:{port}"
    env = dict(os.environ, POGRL_API_TOKEN=token)
    launcher = subprocess.Popen(
        pogrl_command("train", "--steps", "10000000", "--actors", "2", "--run-dir", str(tmp_path / "run"),
                      "--no-progress", "--api-port", str(port)),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
    )
    client = httpx.Client(base_url=url, timeout=5.0)

    def status() -> dict[str, Any]:
        try:
            response = client.get("/api/v1/status")
        except httpx.TransportError:
            return {}
        return response.json() if response.status_code == 200 else {}

    try:
        wait_for(lambda: status().get("iteration", 0) >= 1 and len(status()["actors"]) == 2, 120,
                 "a first iteration seen by the API", launcher)
        body = status()
        assert set(body) >= STATUS_FIELDS
        assert all(set(actor) >= ACTOR_FIELDS for actor in body["actors"])
        assert all(actor["alive"] for actor in body["actors"])
        assert client.get("/healthz").status_code == 200
        prometheus = client.get("/metrics").text
        assert "pogrl_samples_total" in prometheus or "\npogrl_samples " in prometheus
        assert "pogrl_p_partial" in prometheus
        assert client.get("/api/v1/metrics", params={"since": 0}).json()["records"]

        refused = client.post("/api/v1/control", json={"command": "pause"})
        assert refused.status_code == 401
        headers = {"Authorization": f"Bearer {token}"}
        assert client.post("/api/v1/control", json={"command": "pause"}, headers=headers).status_code in (200, 202)
        print("injected: pause with the token")
        wait_for(lambda: status().get("paused") is True, 30, "the pause to reach the scheduler", launcher)
        samples = []
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline:  # watch the counter over two seconds of pause
            samples.append(status()["global_samples"])
        assert len(set(samples[len(samples) // 2 :])) == 1, "samples kept growing while paused"
        assert client.post("/api/v1/control", json={"command": "resume"}, headers=headers).status_code in (200, 202)
        paused_at = samples[-1]
        wait_for(lambda: status()["global_samples"] > paused_at, 60, "samples to grow after resume", launcher)
        print(f"observed: samples held at {paused_at} while paused, grew after resume")
    finally:
        client.close()
        children = descendants_of(launcher.pid)
        interrupt(launcher)
        wait_for(lambda: alive(children) == [], 30, "every child to exit")
