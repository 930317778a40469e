"""`pogrl cluster`: up (the compose topology as local processes), health (container healthchecks),
actor-index (the index of an actor replica). Also runnable alone: python -m pogrl.cli.cluster."""

from __future__ import annotations

import json
import sys
import threading
from pathlib import Path
from typing import Annotated

import typer

from pogrl.services.runtime.topology import ROUTER_PORT, SERVICES, Service


def _cluster_app() -> typer.Typer:
    cluster = typer.Typer(add_completion=False, no_args_is_help=True,
                          help="The compose topology without Docker, and the containers' health checks.")

    @cluster.command()
    def up(
        config: Annotated[Path, typer.Option("--config", help="The run config every service reads.")],
        actors: Annotated[int | None, typer.Option(help="Actor processes (default: the config's actors).")] = None,
        run_dir: Annotated[Path | None, typer.Option(help="The learner's run directory (default runs/RUN_ID).")]
        = None,
        connect: Annotated[str | None, typer.Option(help="Router endpoint the services dial "
                                                          "(default tcp/127.0.0.1:7447).")] = None,
        listen: Annotated[str | None, typer.Option(help="Router listen endpoint (default: the --connect one).")]
        = None,
        services: Annotated[str | None, typer.Option(help=f"Comma-separated roles to start here "
                                                          f"(default all: {','.join(SERVICES)}).")] = None,
        api: Annotated[bool, typer.Option("--api/--no-api", help="Start the API service.")] = True,
        api_port: Annotated[int, typer.Option("--api-port")] = 8000,
        resume: Annotated[bool, typer.Option(help="The learner resumes from RUN_DIR's checkpoint.")] = False,
        exit_when_done: Annotated[bool, typer.Option(help="Stop everything once the learner reports the run "
                                                          "done.")] = False,
        dry_run: Annotated[bool, typer.Option(help="Print the services' commands as JSON and exit.")] = False,
    ) -> None:
        """Start the services deploy/compose.yml names, as local processes, from one config file."""
        from pogrl.services.config.settings import ConfigError, load_config
        from pogrl.services.runtime.cluster import Cluster, ClusterError
        from pogrl.services.runtime.topology import Placement
        from pogrl.services.runtime.worker import install_stop_signals

        try:
            run_config = load_config(config)
        except ConfigError as error:
            typer.echo(str(error), err=True)
            raise typer.Exit(2) from error
        only = tuple(s.strip() for s in services.split(",")) if services else None
        unknown = [s for s in only or () if s not in SERVICES]
        if unknown:
            typer.echo(f"unknown service {', '.join(unknown)}; one of {', '.join(SERVICES)}", err=True)
            raise typer.Exit(2)
        endpoint = connect or f"tcp/127.0.0.1:{ROUTER_PORT}"
        directory = run_dir or Path("runs") / run_config.run_id
        placement = Placement(config=str(config.resolve()), connect=endpoint, listen=listen or endpoint,
                              run_dir=str(directory.resolve()), api_port=api_port,
                              router_config=run_config.bus.security.enabled, resume=resume, scheduler_state=True)
        n_actors = run_config.actors if actors is None else actors
        cluster = Cluster(run_config, placement, n_actors, directory / "logs", api=api, only=only)
        if dry_run:
            typer.echo(json.dumps([{"name": s.name, "role": s.role, "args": list(s.args),
                                    "environment": s.environment} for s in cluster.services()], indent=2))
            return
        stop = threading.Event()
        install_stop_signals(stop)

        def started(chosen: list[Service]) -> None:
            typer.echo(f"started {', '.join(s.name for s in chosen)}; logs in {directory / 'logs'}", err=True)

        try:
            cluster.run(stop, exit_when_done=exit_when_done, on_started=started)
        except ClusterError as error:
            typer.echo(f"cluster failed: {error}", err=True)
            raise typer.Exit(1) from error
        typer.echo("all services stopped", err=True)

    @cluster.command()
    def health(
        command_file: Annotated[Path | None, typer.Option(help="NUL-separated command of the service "
                                                               "(written by deploy/entrypoint.sh).")] = None,
        command: Annotated[list[str] | None, typer.Argument(help="Or the service's command: ROLE OPTIONS...")]
        = None,
        timeout_s: Annotated[float, typer.Option(help="How long to wait for the service.")] = 5.0,
    ) -> None:
        """Exit 0 when the service is healthy (api: /healthz; router: accepts a session; others: their
        liveliness token is visible through the router), else 1 with the reason."""
        from pogrl.services.runtime.cluster import ClusterError, check_health, parse_command

        if command_file is not None:
            args = [a for a in command_file.read_bytes().decode().split("\0") if a]
        else:
            args = list(command or [])
        if args and args[0] == "pogrl":
            args = args[1:]
        try:
            target = parse_command(args)
            typer.echo(check_health(target, timeout_s))
        except (ClusterError, ValueError) as error:
            typer.echo(f"unhealthy: {error}", err=True)
            raise typer.Exit(1) from error

    @cluster.command("actor-index")
    def actor_index_command() -> None:
        """Print this actor replica's index ($POGRL_ACTOR_INDEX, the compose replica number, or the host name)."""
        from pogrl.services.runtime.cluster import actor_index

        typer.echo(str(actor_index()))

    return cluster


def register(app: typer.Typer) -> None:
    """Add `pogrl cluster` (up, health, actor-index)."""
    app.add_typer(_cluster_app(), name="cluster")


def main() -> None:
    app = typer.Typer(add_completion=False, no_args_is_help=True)
    register(app)
    app(["cluster", *sys.argv[1:]])


if __name__ == "__main__":
    main()
