"""`pogrl secrets init`: a deployment's bus credentials (docs/security.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def _secrets_app() -> typer.Typer:
    app = typer.Typer(add_completion=False, no_args_is_help=True, help="A deployment's bus credentials.")

    @app.command()
    def init(
        directory: Annotated[Path, typer.Argument(help="Where to write them (made owner-only).")],
        run_id: Annotated[str, typer.Option("--run-id", help="The run whose keys the access control names.")],
        actors: Annotated[int, typer.Option(help="Actor users actor-0 .. actor-(N-1): at least as many as will "
                                                 "run.")] = 8,
        robot: Annotated[list[str] | None, typer.Option(
            "--robot", help="A robot's (or foreign client's) actor id, repeatable (default robot-0).")] = None,
        hosts: Annotated[list[str] | None, typer.Option(
            "--hosts", help="Names and addresses clients dial the router by, comma-separated or repeated "
                            "(router, pogrl-router, localhost and 127.0.0.1 are always in).")] = None,
        tls: Annotated[bool, typer.Option("--tls/--no-tls", help="Also a CA and the router's certificate "
                                                               "(openssl).")] = True,
        container_readable: Annotated[bool, typer.Option(
            help="Secret files 0644 inside the 0700 directory, for compose (its file secrets keep the host "
                 "file's mode and the containers run as uid 10001).")] = False,
        force: Annotated[bool, typer.Option(help="Replace existing credentials.")] = False,
    ) -> None:
        """Per-role users with random passwords, the router's user dictionary and access control, an API
        token, a CA and the router's certificate, and the run config fragment that uses them."""
        from pogrl.services.bus.credentials import (
            DEFAULT_HOSTS,
            DEFAULT_ROBOTS,
            SECURITY_FILE,
            SecretsError,
            init_deployment,
        )

        names = [h.strip() for item in hosts or [] for h in item.split(",") if h.strip()] or list(DEFAULT_HOSTS)
        try:
            written = init_deployment(directory, run_id, actors, tuple(robot or DEFAULT_ROBOTS), names, tls=tls,
                                      container_readable=container_readable, force=force)
        except (SecretsError, ValueError) as error:
            typer.echo(str(error), err=True)
            raise typer.Exit(2) from error
        typer.echo(f"wrote {len(written)} files to {directory} (run config fragment: {directory / SECURITY_FILE}; "
                   f"keep {directory / 'ca.key'} offline)")

    return app


def register(app: typer.Typer) -> None:
    """Add `pogrl secrets` (init)."""
    app.add_typer(_secrets_app(), name="secrets")
