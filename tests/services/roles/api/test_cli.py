"""`pogrl status`, `pogrl control` and `pogrl api` through typer's runner on a fresh app."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from pogrl.cli.api import load_api_config, register
from pogrl.proto import Command, Decoder, Keys
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.roles.api.server import ApiService

from .conftest import TOKEN
from .synthetic import SyntheticRun, wait_until

runner = CliRunner()


@pytest.fixture
def cli() -> typer.Typer:
    app = typer.Typer()
    register(app)
    return app


def test_status_as_a_table_and_as_json(cli: typer.Typer, api: tuple[ApiService, str], hub: MemoryHub) -> None:
    service, url = api
    bus = MemoryBus(hub)
    run = SyntheticRun(bus, actors=2)
    run.join_actors()
    run.step()
    wait_until(lambda: service.context.snapshot().iteration == 1, what="the first iteration")
    result = runner.invoke(cli, ["status", "--url", url], env={"COLUMNS": "160"})
    assert result.exit_code == 0, result.output
    for text in ("run run", "cartpole", "256 / 8192", "actor-0", "actor-1", "node-a", "full / mixed / partial"):
        assert text in result.output
    result = runner.invoke(cli, ["status", "--url", url, "--json"])
    assert result.exit_code == 0
    assert json.loads(result.output)["global_samples"] == 256
    run.close()
    bus.close()


def test_status_of_an_unreachable_api_fails_cleanly(cli: typer.Typer, free_port: object) -> None:
    assert callable(free_port)
    result = runner.invoke(cli, ["status", "--url", f"http://127.0.0.1:{free_port()}"])
    assert result.exit_code == 1
    assert "cannot reach" in result.output


def test_control_sends_a_command(cli: typer.Typer, api: tuple[ApiService, str], hub: MemoryHub) -> None:
    _, url = api
    bus = MemoryBus(hub)
    commands = bus.subscribe(Keys("run").command)
    result = runner.invoke(cli, ["control", "pause", "--url", url, "--token", TOKEN])
    assert result.exit_code == 0, result.output
    assert "pause sent to run run" in result.output
    sample = commands.inbox.get(timeout=5)
    assert sample is not None
    assert Decoder(Command).decode(sample.payload).command == "pause"
    result = runner.invoke(cli, ["control", "set_schedule", "--n-mix", "500", "--url", url],
                           env={"POGRL_API_TOKEN": TOKEN})
    assert result.exit_code == 0, result.output
    assert '{"n_mix": 500}' in result.output
    bus.close()


def test_control_errors(cli: typer.Typer, api: tuple[ApiService, str]) -> None:
    _, url = api
    result = runner.invoke(cli, ["control", "pause", "--url", url, "--token", "wrong-token-0123456789"])
    assert (result.exit_code, "HTTP 401: invalid bearer token" in result.output) == (1, True)
    result = runner.invoke(cli, ["control", "pause", "--url", url], env={"POGRL_API_TOKEN": ""})
    assert result.exit_code == 2
    assert "needs a token" in result.output
    result = runner.invoke(cli, ["control", "explode", "--url", url, "--token", TOKEN])
    assert result.exit_code == 2
    assert "unknown command" in result.output
    result = runner.invoke(cli, ["control", "set_schedule", "--url", url, "--token", TOKEN])
    assert result.exit_code == 1
    assert "HTTP 422" in result.output


def test_api_refuses_to_listen_beyond_loopback_without_a_token(cli: typer.Typer) -> None:
    result = runner.invoke(cli, ["api", "--host", "0.0.0.0", "--api-port", "0"], env={"POGRL_API_TOKEN": ""})
    assert result.exit_code == 2
    assert "non-loopback" in result.output


def test_api_refuses_a_placeholder_token(cli: typer.Typer) -> None:
    result = runner.invoke(cli, ["api", "--api-port", "0"], env={"POGRL_API_TOKEN": "changeme"})
    assert result.exit_code == 2
    assert "placeholder" in result.output


def test_api_settings_come_from_the_config_file(tmp_path: Path) -> None:
    path = tmp_path / "run.yaml"
    path.write_text("run_id: exp-1\nsteps: 1000\napi:\n  port: 9001\n  host: 127.0.0.1\n")
    config, settings = load_api_config(path)
    assert (config.run_id, config.steps, settings.port) == ("exp-1", 1000, 9001)
    path.write_text("api:\n  prot: 9001\n")
    with pytest.raises(ValueError, match="prot"):
        load_api_config(path)
