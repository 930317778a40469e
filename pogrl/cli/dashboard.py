"""`pogrl dashboard RUN_DIR`: a run's dashboard served from its files, without a bus (finished or running)."""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Annotated

import typer


def register(app: typer.Typer) -> None:
    """Add the `dashboard` command to `app`."""
    app.command("dashboard")(dashboard)


def dashboard(
    run_dir: Annotated[Path, typer.Argument(help="A run directory of `pogrl train` (config.yaml, metrics.jsonl, "
                                                 "summary.json).")],
    port: Annotated[int, typer.Option("--port", min=0, max=65535, help="Port on 127.0.0.1; 0: any free one.")]
    = 8000,
) -> None:
    """Serve RUN_DIR's dashboard and read-only status API from its files until interrupted (Ctrl-C)."""
    from pogrl.services.config.settings import ConfigError
    from pogrl.services.roles.api.run_dir import RunDirError, RunDirService
    from pogrl.services.roles.api.settings import ApiSettings
    from pogrl.services.runtime.worker import install_stop_signals

    try:
        service = RunDirService(run_dir, ApiSettings(port=port))
    except (RunDirError, ConfigError) as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(2) from error
    stop = threading.Event()
    install_stop_signals(stop)
    try:
        service.run(stop, on_start=lambda url: typer.echo(f"dashboard of {run_dir}: {url}/", err=True))
    except RuntimeError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(1) from error
