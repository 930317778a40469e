"""`pogrl cluster`: the dry run shows the topology, actor indices, health checks against real sessions."""

from __future__ import annotations

import json
import threading
from collections.abc import Callable
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from pogrl.cli.cluster import register
from pogrl.proto import Keys
from pogrl.services.bus.zenoh_bus import ZenohBus
from pogrl.services.config.settings import BusSettings
from pogrl.services.runtime.cluster import ClusterError, actor_index, check_health, parse_command
from pogrl.services.runtime.topology import ENVIRONMENT, SERVICES


def _app() -> typer.Typer:
    app = typer.Typer()
    app.command()(lambda: None)  # a second command keeps `cluster` a subcommand
    register(app)
    return app


def test_up_dry_run_lists_the_compose_services(tmp_path: Path) -> None:
    config = tmp_path / "run.yaml"
    config.write_text("run_id: dry\nactors: 2\n")
    result = CliRunner().invoke(_app(), ["cluster", "up", "--config", str(config), "--actors", "3", "--run-dir",
                                         str(tmp_path / "r"), "--connect", "tcp/127.0.0.1:7999", "--dry-run"])
    assert result.exit_code == 0, result.output
    listed = json.loads(result.output)
    assert [s["name"] for s in listed] == ["router", "scheduler", "api", "learner", "actor-0", "actor-1", "actor-2"]
    assert {s["role"] for s in listed} == set(SERVICES)
    assert all(s["environment"] == ENVIRONMENT for s in listed)
    assert listed[0]["args"] == ["router", "--listen", "tcp/127.0.0.1:7999"]
    assert listed[-1]["args"] == ["actor", "--config", str(config.resolve()), "--connect", "tcp/127.0.0.1:7999",
                                  "--index", "2"]
    only = CliRunner().invoke(_app(), ["cluster", "up", "--config", str(config), "--services", "actor,bogus",
                                       "--dry-run"])
    assert only.exit_code == 2
    assert "unknown service bogus" in only.output


def test_actor_index_sources() -> None:
    assert actor_index({"POGRL_ACTOR_INDEX": "7"}, "x", lambda: None) == 7
    assert actor_index({}, "0123abcd", lambda: "pogrl-actor-3.pogrl_default") == 2  # compose replica 3
    assert actor_index({}, "pogrl-actor-4", lambda: None) == 4  # a StatefulSet pod
    hashed = actor_index({}, "pogrl-actor-5d8c7b9f4-xqkzp", lambda: None)
    assert hashed == actor_index({}, "pogrl-actor-5d8c7b9f4-xqkzp", lambda: None) < 1_000_000
    assert hashed != actor_index({}, "pogrl-actor-5d8c7b9f4-bbbbb", lambda: None)


def test_parse_command() -> None:
    target = parse_command(["actor", "--config", "/c.yaml", "--connect", "tcp/r:7447", "--index", "3"])
    assert (target.role, target.config, target.connect, target.index) == ("actor", Path("/c.yaml"), ["tcp/r:7447"], 3)
    assert parse_command(["api", "--api-port=8123", "--host", "0.0.0.0"]).api_port == 8123
    with pytest.raises(ValueError, match="empty"):
        parse_command([])


def test_health_checks_against_a_real_router(tmp_path: Path, free_port: Callable[[], int]) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    config = tmp_path / "run.yaml"
    config.write_text("run_id: health\n")
    with pytest.raises(ClusterError, match="cannot open a session"):
        check_health(parse_command(["router", "--listen", endpoint, "--config", str(config)]), timeout_s=0.5)
    router = ZenohBus(BusSettings(mode="router", listen=[endpoint]))
    learner = ZenohBus(BusSettings(mode="client", connect=[endpoint]))
    try:
        listen_any = endpoint.replace("127.0.0.1", "0.0.0.0")
        assert "accepted a session" in check_health(parse_command(["router", "--listen", listen_any, "--config",
                                                                   str(config)]))
        learner_cmd = parse_command(["learner", "--config", str(config), "--connect", endpoint])
        with pytest.raises(ClusterError, match="no liveliness token"):
            check_health(learner_cmd)
        token = learner.token(Keys("health").alive("learner", "learner"))
        assert "is alive" in check_health(learner_cmd)
        token.close()
        with pytest.raises(ClusterError, match="no liveliness token"):  # a dead service turns unhealthy
            check_health(learner_cmd)
    finally:
        learner.close()
        router.close()


def test_api_health_is_its_healthz(free_port: Callable[[], int]) -> None:
    import http.server

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            self.send_response(200 if self.path == "/healthz" else 404)
            self.end_headers()

        def log_message(self, *args: object) -> None:
            pass

    server = http.server.HTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        assert "answered 200" in check_health(parse_command(["api", "--api-port", str(server.server_port)]))
    finally:
        server.shutdown()
        server.server_close()
    with pytest.raises(ClusterError):
        check_health(parse_command(["api", "--api-port", str(free_port())]), timeout_s=1.0)
