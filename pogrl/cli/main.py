"""The `pogrl` command line."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from pogrl.cli.api import register
from pogrl.cli.cluster import register as register_cluster
from pogrl.cli.config import register as register_config
from pogrl.cli.dashboard import register as register_dashboard
from pogrl.cli.experiment import register as register_experiment
from pogrl.cli.options import (
    ActorsOpt,
    AlgoOpt,
    GuidedModeOpt,
    MaskOpt,
    NMixOpt,
    ObsOpt,
    SeedOpt,
    SetOpt,
    StepsOpt,
    TaskOpt,
    TeacherOpt,
    TrainConfigOpt,
    config_or_exit,
    teacher_sets,
)
from pogrl.cli.policy import register as register_policy
from pogrl.cli.probe import register as register_probe
from pogrl.cli.robot import register as register_robot
from pogrl.cli.secrets import register as register_secrets

if TYPE_CHECKING:  # the CLI imports what a command needs when it runs: `pogrl --help` stays fast
    from pogrl.services.config.settings import RunConfig

app = typer.Typer(add_completion=False, no_args_is_help=True, help="PO-GRL: RL with guided observability.")
register(app)
register_cluster(app)
register_config(app)
register_dashboard(app)
register_experiment(app)
register_policy(app)
register_probe(app)
register_robot(app)
register_secrets(app)

ConfigOpt = Annotated[Path | None, typer.Option("--config", help="YAML run config; flags override it.")]
ConnectOpt = Annotated[list[str] | None, typer.Option("--connect", help="Zenoh endpoint, e.g. tcp/HOST:7447.")]
ParentOpt = Annotated[int | None, typer.Option("--parent-pid", hidden=True)]
LearnersOpt = Annotated[int | None, typer.Option(help="Data-parallel learner processes (ppo, sac; docs/scaling.md).")]


def _show_version(value: bool) -> None:
    if value:
        from pogrl import __version__

        typer.echo(f"pogrl {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_show_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
) -> None:
    """PO-GRL: RL with guided observability."""


def _config(path: Path | None, **overrides: Any) -> RunConfig:
    return config_or_exit(path, **overrides)


@app.command()
def train(
    task: TaskOpt = None,
    algo: AlgoOpt = None,
    obs: ObsOpt = None,
    steps: StepsOpt = None,
    actors: ActorsOpt = None,
    learners: LearnersOpt = None,
    seed: SeedOpt = None,
    mask: MaskOpt = None,
    n_mix: NMixOpt = None,
    guided_mode: GuidedModeOpt = None,
    teacher: TeacherOpt = None,
    run_dir: Annotated[Path, typer.Option(help="Where config, metrics, policy and summary go.")] = Path("runs/latest"),
    config: TrainConfigOpt = None,
    set_items: SetOpt = None,
    resume: Annotated[Path | None, typer.Option(help="Continue the run in this directory from its checkpoint "
                                                     "(its own config; --steps and --actors may change).")] = None,
    in_process: Annotated[bool, typer.Option(help="All services on threads in this process.")] = False,
    api: Annotated[bool, typer.Option("--api/--no-api", help="Serve the status API and dashboard.")] = True,
    api_port: Annotated[int, typer.Option("--api-port", help="Port of the status API and dashboard.")] = 8000,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
    log: Annotated[str | None, typer.Option(
        help="Where each iteration's metrics go, comma-separated: jsonl, csv, tensorboard, wandb (default: "
             "jsonl,csv, and tensorboard where its package is installed).")] = None,
) -> None:
    """Train on this machine: a router, the scheduler, the learner and K actors."""
    started_at = time.time()  # the origin of the summary's time_to_first_sample_s / time_to_first_update_s
    if not in_process and resume is None and config is None and not any("warm_start" in i for i in set_items or ()):
        from pogrl.services.runtime.warm import start_early

        start_early(algo)
    from pogrl.services.config.settings import ConfigError
    from pogrl.services.runtime.launcher import (
        CONFIG_FILE,
        RunFailedError,
        resume_config,
        train_in_process,
        train_processes,
    )

    runner = train_in_process if in_process else train_processes
    if resume is not None and set_items:
        typer.echo("--set does not go with --resume: a resumed run keeps the config it started with "
                   f"({resume / CONFIG_FILE}); only --steps and --actors may change", err=True)
        raise typer.Exit(2)
    try:
        if resume is not None:
            run_config, run_dir = resume_config(resume, steps=steps, actors=actors), resume
        else:
            run_config = config_or_exit(config, [*(set_items or ()), *teacher_sets(teacher)], task=task, algo=algo,
                                        obs=obs, steps=steps,
                                        actors=actors, learners=learners, seed=seed, mask=mask, n_mix=n_mix,
                                        guided_mode=guided_mode,
                                        log=log.split(",") if log else None)
        _check_run(run_config, in_process, run_dir, teacher)
        if api:
            typer.echo(f"status API and dashboard: http://127.0.0.1:{api_port}/", err=True)
        summary = runner(run_config, run_dir, progress=progress, resume=resume is not None,
                         api_port=api_port if api else None, started_at=started_at)
    except ConfigError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(2) from error
    except KeyboardInterrupt:
        typer.echo("interrupted; all services stopped", err=True)
        raise typer.Exit(130) from None
    except RunFailedError as error:
        typer.echo(f"run failed: {error}", err=True)
        raise typer.Exit(1) from error
    from pogrl.services.runtime.result_line import result_line

    typer.echo(json.dumps(summary, indent=2, sort_keys=True))
    typer.echo(result_line(run_config, summary))


@app.command()
def router(
    listen: Annotated[list[str], typer.Option("--listen", help="Endpoint to listen on.")],
    config: ConfigOpt = None,
    insecure: Annotated[bool, typer.Option(help="Listen beyond loopback without authentication and access "
                                                "control (logs a warning on every start).")] = False,
    parent_pid: ParentOpt = None,
) -> None:
    """A Zenoh router for a run's sessions (with --config: the run's bus security)."""
    from pogrl.services.bus.security import BusSecurity
    from pogrl.services.roles.router_service import InsecureRouterError, check_router, run_router
    from pogrl.services.runtime.worker import install_stop_signals, watch_parent

    security = _config(config).bus.security if config else BusSecurity()
    try:
        check_router(listen, security, insecure)
    except InsecureRouterError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(2) from error
    stop = threading.Event()
    install_stop_signals(stop)
    if parent_pid:
        watch_parent(parent_pid, stop)
    run_router(listen, stop, security, insecure)


@app.command()
def scheduler(
    config: ConfigOpt = None,
    connect: ConnectOpt = None,
    run_dir: Annotated[Path | None, typer.Option(help="Where the scheduler keeps its state file.")] = None,
    resume: Annotated[bool, typer.Option(help="Start from RUN_DIR's scheduler state.")] = False,
    parent_pid: ParentOpt = None,
) -> None:
    """The scheduler: global sample counter and mixing probability."""
    from pogrl.services.bus.security import SCHEDULER_USER
    from pogrl.services.roles.scheduler_service import SchedulerService
    from pogrl.services.runtime.role import bus_settings_for, serve_role

    run_config = _config(config)
    if run_dir:
        run_dir.mkdir(parents=True, exist_ok=True)
        if resume:
            _check_scheduler_state(run_dir, run_config.run_id)
    serve_role(bus_settings_for(run_config, connect, SCHEDULER_USER), parent_pid,
           lambda bus, stop: SchedulerService(bus, run_config, run_dir=run_dir, resume=resume).run(stop))


def _check_run(config: RunConfig, in_process: bool, run_dir: Path, teacher: Path | None = None) -> None:
    """Bad input fails here, before anything starts or prints. No local actor is the robot workflow (external
    actors attach to the run's router); in one process nothing can attach, so the run would wait forever."""
    from pogrl.services.config.settings import ConfigError
    from pogrl.services.runtime.launcher import check_task

    check_task(config)
    if teacher is not None and getattr(config.algo_settings, "teacher", None) is None:
        raise ConfigError(f"--teacher goes with an algorithm that takes a teacher (--algo distill); algo is "
                          f"{config.algo}")
    _check_policy(config)
    if config.actors >= 1:
        return
    if in_process:
        raise ConfigError("--actors 0 with --in-process: no actor would step (nothing can attach to an "
                          "in-process run); use --actors >= 1")
    typer.echo(f"--actors 0: no local actor; the run waits for external actors (e.g. pogrl robot --run-dir "
               f"{run_dir}) to attach", err=True)


def _check_policy(config: RunConfig) -> None:
    """The run's policy, and a teacher's, must fit the task (a teacher trained on another task is a config error)."""
    from pogrl.actor.core import task_layout
    from pogrl.learner.policy_spec import expected_policy_spec
    from pogrl.services.config.settings import ConfigError

    layout = task_layout(config.make_task(), config.policy_history_length)
    try:
        expected_policy_spec(config, layout)
        config.algorithm.teacher_spec(config.algo_settings, layout)
    except ValueError as error:
        raise ConfigError(f"invalid config: {error}") from error


def _check_scheduler_state(run_dir: Path, run_id: str) -> None:
    """A scheduler told to resume from an unusable state file exits with one line, not a traceback."""
    from pogrl.scheduler.persistence import SCHEDULER_STATE_FILE, SchedulerStateError, check_state

    try:
        check_state(run_dir / SCHEDULER_STATE_FILE, run_id)
    except SchedulerStateError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(2) from error


def checkpoint_present(run_dir: Path | None) -> bool:
    """Whether a learner started in `run_dir` has a checkpoint to resume from (`--resume-if-present`)."""
    from pogrl.learner.checkpoint import CHECKPOINT_FILE

    if run_dir is None:
        raise typer.BadParameter("--resume-if-present needs --run-dir")
    return (run_dir / CHECKPOINT_FILE).exists()


@app.command()
def learner(
    config: ConfigOpt = None,
    connect: ConnectOpt = None,
    run_dir: Annotated[Path | None, typer.Option(help="Where metrics, policy and summary go.")] = None,
    resume: Annotated[bool, typer.Option(help="Start from RUN_DIR's checkpoint.")] = False,
    resume_if_present: Annotated[bool, typer.Option(
        help="Start from RUN_DIR's checkpoint when there is one, fresh otherwise (a restarted container).")] = False,
    rank: Annotated[int, typer.Option(help="This learner's rank in a group of the config's `learners`.")] = 0,
    world_size: Annotated[int | None, typer.Option(help="The group's size (default and only value: the config's "
                                                        "learners).")] = None,
    group_host: Annotated[str, typer.Option(help="Where rank 0 hosts the group's TCP store.")] = "127.0.0.1",
    group_port: Annotated[int, typer.Option(help="The TCP store's port (learners > 1).")] = 0,
    parent_pid: ParentOpt = None,
) -> None:
    """The learner (or one rank of a learner group): trains on chunks, publishes weights."""
    from pogrl.services.bus.security import LEARNER_USER
    from pogrl.services.roles.learner_service import LearnerService
    from pogrl.services.runtime.role import bus_settings_for, serve_role

    run_config = _config(config)
    spec = _group_spec(run_config.learners, rank, world_size, group_host, group_port)
    if run_dir:
        run_dir.mkdir(parents=True, exist_ok=True)
    resume = resume or (resume_if_present and checkpoint_present(run_dir))

    def body(bus: Any, stop: threading.Event) -> None:
        from pogrl.learner.group import LearnerGroup

        group = None if spec is None else LearnerGroup(spec)
        try:
            LearnerService(bus, run_config, run_dir, resume=resume, group=group).run(stop)
        finally:
            if group is not None:
                group.close()

    serve_role(bus_settings_for(run_config, connect, LEARNER_USER), parent_pid, body)


def _group_spec(learners: int, rank: int, world_size: int | None, host: str, port: int) -> Any:
    """A learner group rank's GroupSpec (None for one learner); a one-line error (exit 2) for what does not fit."""
    if world_size is not None and world_size != learners:
        typer.echo(f"--world-size {world_size} differs from the config's learners {learners}", err=True)
        raise typer.Exit(2)
    if learners == 1:
        return None
    from pogrl.learner.group import GroupSpec

    try:
        return GroupSpec(rank=rank, world=learners, port=port, host=host)
    except ValueError as error:
        typer.echo(f"learner group: {error} (--rank, --group-port)", err=True)
        raise typer.Exit(2) from error


@app.command()
def actor(
    config: ConfigOpt = None,
    connect: ConnectOpt = None,
    index: Annotated[int, typer.Option(help="Actor index: names it and seeds it.")] = 0,
    restart: Annotated[int, typer.Option(help="How many times this actor was restarted (reseeds it).")] = 0,
    slowdown: Annotated[float, typer.Option(
        help="Fault injection (tests): each step takes this many times as long as it would.", min=1.0)] = 1.0,
    parent_pid: ParentOpt = None,
) -> None:
    """An actor: steps environments, publishes chunks."""
    from pogrl.services.roles.actor_service import ActorService
    from pogrl.services.runtime.role import bus_settings_for, serve_role

    run_config = _config(config)
    serve_role(bus_settings_for(run_config, connect, f"actor-{index}"), parent_pid,
           lambda bus, stop: ActorService(bus, run_config, f"actor-{index}", index, restart,
                                          slowdown=slowdown).run(stop))


def main() -> None:
    app()


if __name__ == "__main__":
    main()
