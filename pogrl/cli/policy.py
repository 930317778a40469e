"""`pogrl export` and `pogrl eval`: the trained policy out of a run directory, and its test-time score."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from pogrl.services.config.choices import ExportFormat, View

if TYPE_CHECKING:
    from pogrl.actor.tasks import Task
    from pogrl.policy.saved import SavedPolicy
    from pogrl.services.config.settings import RunConfig

RunDirOpt = Annotated[Path, typer.Option("--run-dir", help="A run directory (config.yaml and policy.pt).")]


def register(app: typer.Typer) -> None:
    """Add the `export` and `eval` commands to `app`."""
    app.command("export")(export)
    app.command("eval")(evaluate)


def run_config(run_dir: Path) -> RunConfig:
    from pogrl.services.config.settings import ConfigError, load_config
    from pogrl.services.runtime.launcher import CONFIG_FILE

    try:
        return load_config(run_dir / CONFIG_FILE)
    except (ConfigError, OSError) as error:
        typer.echo(f"{run_dir}: {error}", err=True)
        raise typer.Exit(2) from error


def run_task_and_policy(config: RunConfig, run_dir: Path) -> tuple[Task, SavedPolicy]:
    """The run's task and its saved policy; ValueError when there is no policy or the two no longer fit."""
    from pogrl.actor.core import task_layout
    from pogrl.policy.saved import load_policy

    saved = load_policy(run_dir)
    task = config.make_task()
    if task_layout(task, saved.layout.length) != saved.layout:
        raise ValueError(f"the run's task no longer matches its policy's input layout {saved.layout}")
    return task, saved


def export(
    run_dir: RunDirOpt,
    format_name: Annotated[ExportFormat, typer.Option("--format", help="The model file's format.")] = "onnx",
    out: Annotated[Path | None, typer.Option(help="Model file (default: RUN_DIR/policy.onnx or policy.ts.pt).")]
    = None,
) -> None:
    """Write the partial-view policy (deterministic actions) and a JSON sidecar describing its history input."""
    import gymnasium as gym
    import numpy as np

    from pogrl.learner.export import ExportError, ExportInfo, bounds, export_policy
    from pogrl.policy.saved import load_policy

    config = run_config(run_dir)
    task = config.make_task()
    env = task.make_env()
    space = env.action_space
    env.close()
    low, high = (space.low, space.high) if isinstance(space, gym.spaces.Box) else (None, None)
    info = ExportInfo(task=config.task, run_id=config.run_id, observation_names=task.observation_names,
                      action_low=None if low is None else bounds(np.asarray(low).ravel().tolist()),
                      action_high=None if high is None else bounds(np.asarray(high).ravel().tolist()))
    try:
        saved = load_policy(run_dir)
        target = out or run_dir / ("policy.onnx" if format_name == "onnx" else "policy.ts.pt")
        written = export_policy(saved, format_name, target, info)
    except ExportError as error:
        typer.echo(f"export failed: {error}", err=True)
        raise typer.Exit(1) from error
    except ValueError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(2) from error
    typer.echo(json.dumps({"model": str(written.model), "sidecar": str(written.sidecar)}))


def evaluate(
    run_dir: RunDirOpt,
    episodes: Annotated[int, typer.Option(min=1, help="Whole episodes to play.")] = 40,
    obs: Annotated[View, typer.Option(help="The view the policy acts on.")] = "partial",
    stochastic: Annotated[bool, typer.Option(help="Sample actions instead of the deterministic argmax / mean.")]
    = False,
    seed: Annotated[int, typer.Option(help="Episode k is reset with seed + k.")] = 10_000,
    robot: Annotated[Path | None, typer.Option(help="Evaluate on the robot side: a robot config (YAML).")] = None,
    returns: Annotated[bool, typer.Option(help="Also print every episode's return.")] = False,
) -> None:
    """Test-time evaluation on this machine (no bus): JSON with the mean return, its standard error,
    the success rate where the task defines success and the discounted mean where it has a discount."""
    from pogrl.actor.evaluation import EvalSettings
    from pogrl.actor.evaluation import evaluate as run_evaluation
    from pogrl.actor.robot.config import load_robot_config
    from pogrl.actor.robot.driver import RobotDriver
    from pogrl.actor.robot.sim import robot_driver, sim_robot_spec
    from pogrl.actor.robot.task_driver import TaskDriver
    from pogrl.policy.greedy import eval_policy

    config = run_config(run_dir)
    try:
        task, saved = run_task_and_policy(config, run_dir)
        robot_config = load_robot_config(robot) if robot else None
        driver: RobotDriver
        if robot_config is None:
            driver = TaskDriver(task)
        else:
            spec = sim_robot_spec(config.task, config.mask, config.observation_tables, config.task_options,
                                  robot_config)
            driver = robot_driver(spec, robot_config.separate_process)
    except ValueError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(2) from error
    try:
        settings = EvalSettings(episodes=episodes, view=obs, seed=seed)
        result = run_evaluation(driver, eval_policy(saved, stochastic, seed), saved.layout, settings,
                                discount=task.discount, has_success=task.success_key is not None)
    except ValueError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(2) from error
    finally:
        driver.close()
    report = {"run_dir": str(run_dir), "task": config.task, "policy_version": saved.version,
              "stochastic": stochastic, "robot": str(robot) if robot else None, **result.as_dict(returns)}
    typer.echo(json.dumps(report, indent=2))
