"""`pogrl api`, `pogrl status` and `pogrl control`: the API service and its command-line clients."""

from __future__ import annotations

import json
import logging
import os
import threading
import urllib.error
import urllib.request
from pathlib import Path
from typing import Annotated, Any

import typer

DEFAULT_URL = "http://127.0.0.1:8000"
URL_ENV = "POGRL_API_URL"
TIMEOUT_S = 10.0

UrlOpt = Annotated[str | None, typer.Option("--url", help=f"API address (default ${URL_ENV} or {DEFAULT_URL}).")]
TokenOpt = Annotated[str | None, typer.Option("--token", help="Bearer token (default $POGRL_API_TOKEN).",
                                              show_default=False)]
RunDirOpt = Annotated[Path | None, typer.Option("--run-dir", help="A run of `pogrl train`: its API address and "
                                                                  "token from RUN_DIR (--url and --token win).")]


class ClientError(RuntimeError):
    pass


def _url(url: str | None) -> str:
    return (url or os.environ.get(URL_ENV) or DEFAULT_URL).rstrip("/")


def from_run_dir(run_dir: Path | None, url: str | None, token: str | None) -> tuple[str | None, str | None]:
    """(url, token): the given ones, else those a local run left in RUN_DIR, else $POGRL_API_TOKEN."""
    if run_dir is not None:
        from pogrl.services.bus.credentials import read_api_token, read_api_url

        url = url or read_api_url(run_dir)
        token = token or read_api_token(run_dir)
    return url, token or os.environ.get("POGRL_API_TOKEN")


def request_json(method: str, url: str, body: dict[str, Any] | None = None, token: str | None = None) -> Any:
    """One JSON request with the standard library; ClientError with the server's message on failure."""
    data = json.dumps(body).encode() if body is not None else None
    request = urllib.request.Request(url, data=data, method=method)
    request.add_header("Accept", "application/json")
    if data is not None:
        request.add_header("Content-Type", "application/json")
    if token:
        request.add_header("Authorization", f"Bearer {token}")
    if not url.startswith(("http://", "https://")):
        raise ClientError(f"{url} is not an http(s) URL")
    try:
        with urllib.request.urlopen(request, timeout=TIMEOUT_S) as response:
            return json.loads(response.read())
    except urllib.error.HTTPError as error:
        try:
            message = json.loads(error.read()).get("message", error.reason)
        except (ValueError, AttributeError):
            message = error.reason
        raise ClientError(f"HTTP {error.code}: {message}") from error
    except (urllib.error.URLError, OSError) as error:
        raise ClientError(f"cannot reach {url}: {getattr(error, 'reason', error)}") from error


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def render_status(status: dict[str, Any]) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    run = Table(title=f"run {status['run_id']}", show_header=False, title_justify="left")
    run.add_column(style="bold")
    run.add_column()
    by_view = status["return_last40_by_view"]
    rows = [
        ("task / algo / obs", f"{status['task']} / {status['algo']} / {status['obs']}"),
        ("phase", status["phase"] + (" (paused)" if status.get("paused") else "")),
        ("samples", f"{status['global_samples']} / {status['target_samples']}"),
        ("iteration / policy", f"{status['iteration']} / v{status['policy_version']}"),
        ("p_partial", _fmt(status["p_partial"], 3) + (f"  (N_MIX {status['n_mix']})" if status.get("n_mix") else "")),
        ("throughput", f"{_fmt(status['env_steps_per_s'], 0)} env steps/s, {_fmt(status['updates_per_s'])} updates/s"),
        ("return (last 40)", _fmt(status["return_last40"])),
        ("  full / mixed / partial",
         f"{_fmt(by_view['full'])} / {_fmt(by_view['mixed'])} / {_fmt(by_view['partial'])}"),
        ("rejected", ", ".join(f"{k}: {v}" for k, v in sorted(status["rejected"].items())) or "none"),
        ("dropped", ", ".join(f"{k}: {v}" for k, v in sorted(status["dropped"].items())) or "none"),
        ("duplicates", str(status["duplicates"])),
    ]
    for name, value in rows:
        run.add_row(name, value)
    console.print(run)
    actors = Table(title="actors", title_justify="left")
    for column in ("id", "host", "pid", "alive", "policy", "lag", "steps", "steps/s", "restarts"):
        actors.add_column(column)
    for actor in status["actors"]:
        actors.add_row(actor["id"], actor["host"], str(actor["pid"]), "yes" if actor["alive"] else "[red]no[/red]",
                       f"v{actor['policy_version']}", str(actor.get("policy_lag", "-")), str(actor["steps"]),
                       _fmt(actor.get("steps_per_s"), 0), str(actor["restarts"]))
    console.print(actors)


def load_api_config(path: Path | None) -> tuple[Any, Any]:
    """(RunConfig, ApiSettings) from one YAML file; its `api:` section holds the API's settings."""
    from pogrl.services.config.settings import load_config

    config = load_config(path)
    return config, config.api


def register(app: typer.Typer) -> None:
    """Add `api`, `status` and `control` to the pogrl CLI."""

    @app.command()
    def api(
        config: Annotated[Path | None, typer.Option("--config", help="YAML run config (with an api: section).")]
        = None,
        connect: Annotated[list[str] | None, typer.Option("--connect", help="Zenoh endpoint, e.g. tcp/HOST:7447.")]
        = None,
        api_port: Annotated[int | None, typer.Option("--api-port", help="Port to serve on (default 8000).")] = None,
        host: Annotated[str | None, typer.Option("--host", help="Address to bind (default 127.0.0.1).")] = None,
        token_file: Annotated[Path | None, typer.Option("--token-file", help="File with the bearer token.")] = None,
        parent_pid: Annotated[int | None, typer.Option("--parent-pid", hidden=True)] = None,
    ) -> None:
        """The status/control API and dashboard: subscribes to the run's bus, serves HTTP."""
        from pydantic import ValidationError

        from pogrl.services.config.settings import ConfigError, format_validation_error
        from pogrl.services.roles.api.server import ApiService
        from pogrl.services.roles.api.settings import SecurityError, check_bind, resolve_token

        try:
            run_config, settings = load_api_config(config)
            updates = {k: v for k, v in {"port": api_port, "host": host, "token_file": token_file}.items()
                       if v is not None}
            settings = settings.model_validate({**settings.model_dump(), **updates})
            token = resolve_token(settings)
            check_bind(settings.host, token)  # refuse an unsafe bind before opening the bus
        except ValidationError as error:
            typer.echo(format_validation_error(error), err=True)
            raise typer.Exit(2) from error
        except (ConfigError, SecurityError, ValueError) as error:
            typer.echo(str(error), err=True)
            raise typer.Exit(2) from error
        from pogrl.services.bus.security import API_USER
        from pogrl.services.runtime.role import bus_settings_for, serve_role

        def body(bus: Any, stop: threading.Event) -> None:
            service = ApiService(bus, run_config, settings, token, resolve=False)
            service.run(stop, on_start=lambda url: logging.getLogger("pogrl").info(
                "API serving %s (control %s)", url, "enabled" if token else "disabled: no token"))

        serve_role(bus_settings_for(run_config, connect, API_USER), parent_pid, body)

    @app.command()
    def status(
        url: UrlOpt = None,
        as_json: Annotated[bool, typer.Option("--json", help="Print the raw JSON.")] = False,
        token: TokenOpt = None,
        run_dir: RunDirOpt = None,
    ) -> None:
        """Show a run's status from its API."""
        url, token = from_run_dir(run_dir, url, token)
        try:
            body = request_json("GET", f"{_url(url)}/api/v1/status", token=token)
        except ClientError as error:
            typer.echo(str(error), err=True)
            raise typer.Exit(1) from error
        if as_json:
            typer.echo(json.dumps(body, indent=2, sort_keys=True))
        else:
            render_status(body)

    @app.command()
    def control(
        command: Annotated[str, typer.Argument(help="pause, resume, checkpoint, stop or set_schedule.")],
        url: UrlOpt = None,
        token: TokenOpt = None,
        n_mix: Annotated[int | None, typer.Option("--n-mix", help="set_schedule: samples until p_partial is 1.")]
        = None,
        schedule: Annotated[str | None, typer.Option("--schedule", help="set_schedule: linear, full or partial.")]
        = None,
        run_dir: RunDirOpt = None,
    ) -> None:
        """Send a command to a run through its API (needs the token)."""
        allowed = ("pause", "resume", "checkpoint", "stop", "set_schedule")
        if command not in allowed:
            typer.echo(f"unknown command {command!r}; one of {', '.join(allowed)}", err=True)
            raise typer.Exit(2)
        body: dict[str, Any] = {"command": command}
        if command == "set_schedule":
            body.update({k: v for k, v in {"n_mix": n_mix, "schedule": schedule}.items() if v is not None})
        elif n_mix is not None or schedule is not None:
            typer.echo("--n-mix and --schedule only go with set_schedule", err=True)
            raise typer.Exit(2)
        url, token = from_run_dir(run_dir, url, token)
        if not token:
            typer.echo("control needs a token: --token, $POGRL_API_TOKEN or --run-dir", err=True)
            raise typer.Exit(2)
        try:
            reply = request_json("POST", f"{_url(url)}/api/v1/control", body, token=token)
        except ClientError as error:
            typer.echo(str(error), err=True)
            raise typer.Exit(1) from error
        typer.echo(f"{reply['command']} sent to run {reply['run_id']}"
                   + (f" with {json.dumps(reply['args'], sort_keys=True)}" if reply["args"] else ""))
