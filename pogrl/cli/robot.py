"""`pogrl robot`: the robot actor, attached to a running run (`pogrl train`, or roles started by hand)."""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Annotated

import typer

from pogrl.cli.policy import RunDirOpt, run_config
from pogrl.core import Bus

ParentOpt = Annotated[int | None, typer.Option("--parent-pid", hidden=True)]


def register(app: typer.Typer) -> None:
    app.command("robot")(robot)


def robot(
    run_dir: RunDirOpt,
    robot_config: Annotated[Path | None, typer.Option("--robot", help="Robot config (YAML): its task options "
                                                      "(perturbed dynamics), control rate, id.")] = None,
    connect: Annotated[list[str] | None, typer.Option("--connect", help="Zenoh endpoint of the run's router "
                                                      "(default: RUN_DIR/router_endpoint).")] = None,
    parent_pid: ParentOpt = None,
) -> None:
    """Drive the simulated robot at its control rate as an actor of the run in RUN_DIR, until the run ends."""
    from pogrl.actor.robot.config import load_robot_config
    from pogrl.actor.robot.sim import robot_driver, sim_robot_spec
    from pogrl.services.bus.credentials import attach_user
    from pogrl.services.roles.robot_service import RobotService
    from pogrl.services.runtime.launcher import ENDPOINT_FILE
    from pogrl.services.runtime.role import bus_settings_for, serve_role

    config = run_config(run_dir)
    endpoint_file = run_dir / ENDPOINT_FILE
    if not connect and endpoint_file.exists():
        connect = [endpoint_file.read_text().strip()]
    try:
        settings = load_robot_config(robot_config)
    except ValueError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(2) from error
    spec = sim_robot_spec(config.task, config.mask, config.observation_tables, config.task_options, settings)
    driver = robot_driver(spec, settings.separate_process)
    services: list[RobotService] = []

    def body(bus: Bus, stop: threading.Event) -> None:
        services.append(RobotService(bus, config, settings, driver))
        services[0].run(stop)

    try:
        user = attach_user(config.bus.security, settings.actor_id)  # its own credential, or a local run's
        serve_role(bus_settings_for(config, connect, user), parent_pid, body)
    finally:
        driver.close()
    if services:
        typer.echo(json.dumps(services[0].summary(), sort_keys=True))
