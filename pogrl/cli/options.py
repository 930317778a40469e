"""The options that shape a run config, shared by `pogrl train` and `pogrl config show`, and the loader behind
them. Importing this module imports neither torch nor gymnasium: `pogrl --help` stays fast."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from pogrl.learner.registry import builtin_names
from pogrl.services.config.choices import GuidedMode, ObsMode

if TYPE_CHECKING:
    from pogrl.services.config.settings import RunConfig

TrainConfigOpt = Annotated[Path | None, typer.Option("--config", help="YAML run config; --set and the flags "
                                                                     "override it.")]
SetOpt = Annotated[list[str] | None, typer.Option(
    "--set", metavar="FIELD=VALUE", show_default=False,
    help="Any config field, e.g. ppo.lr=5e-4 (VALUE is YAML; repeatable; wins over --config, the flags win over "
         "it; the fields: pogrl config show).")]
TaskOpt = Annotated[str | None, typer.Option(help="Task id: cartpole, gym:<id>, rocksample-4-4, ...")]
AlgoOpt = Annotated[str | None, typer.Option(
    metavar="ALGO", help=f"Algorithm: {', '.join(builtin_names())}, or one a plugin registers (its settings: the "
                         "config section of that name).")]
ObsOpt = Annotated[ObsMode | None, typer.Option(help="The view acted on and trained; guided fades the full view out.")]
StepsOpt = Annotated[int | None, typer.Option(help="Sample budget.")]
ActorsOpt = Annotated[int | None, typer.Option(help="Actor processes.")]
SeedOpt = Annotated[int | None, typer.Option()]
MaskOpt = Annotated[str | None, typer.Option(help="Dims zeroed in the partial view, e.g. 1,3 or 2-6.")]
NMixOpt = Annotated[int | None, typer.Option(help="Guided: samples until p_partial is 1.")]
GuidedModeOpt = Annotated[GuidedMode | None, typer.Option(
    help="Guided, on-policy: act (each step's view drawn on the actor) or relabel (paper's Algorithm 1).")]
TeacherOpt = Annotated[Path | None, typer.Option(
    metavar="RUN_DIR", help="--algo distill: the teacher, a run directory (or its policy.pt) whose policy acts on "
                            "this task's full view (distill.teacher).")]


def teacher_sets(teacher: Path | None) -> list[str]:
    """The `--set` item of `--teacher`: its absolute path as distill.teacher (a JSON string is YAML)."""
    return [] if teacher is None else [f"distill.teacher={json.dumps(str(teacher.expanduser().absolute()))}"]


def config_or_exit(path: Path | None, sets: Sequence[str] = (), **overrides: Any) -> RunConfig:
    """The run config from `path`, `--set` items and flags (see settings.build_config); a bad one ends the
    command with its one-line message and exit code 2."""
    from pogrl.services.config.settings import ConfigError, load_config

    try:
        return load_config(path, sets, **overrides)
    except ConfigError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(2) from error
