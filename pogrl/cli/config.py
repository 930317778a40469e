"""`pogrl config show|schema|docs`: the resolved run config with every field explained, its JSON Schema, and
the reference docs/configuration.md is generated from."""

from __future__ import annotations

import json

import typer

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
    TrainConfigOpt,
    config_or_exit,
)


def show(
    task: TaskOpt = None,
    algo: AlgoOpt = None,
    obs: ObsOpt = None,
    steps: StepsOpt = None,
    actors: ActorsOpt = None,
    seed: SeedOpt = None,
    mask: MaskOpt = None,
    n_mix: NMixOpt = None,
    guided_mode: GuidedModeOpt = None,
    config: TrainConfigOpt = None,
    set_items: SetOpt = None,
) -> None:
    """Print the config.yaml `pogrl train` with these flags would write, each field with its description."""
    from pogrl.services.config.docs import commented_yaml
    from pogrl.services.config.settings import run_config_schema

    resolved = config_or_exit(config, set_items or (), task=task, algo=algo, obs=obs, steps=steps, actors=actors,
                              seed=seed, mask=mask, n_mix=n_mix, guided_mode=guided_mode)
    header = [f"Run config: task {resolved.task}, algo {resolved.algo}, obs {resolved.obs}, task presets applied, "
              "as `pogrl train` writes it",
              "to RUN_DIR/config.yaml (where a local run also fills bus.security with its own credentials).",
              "Each field: its description [its default]. Loads back with --config; reference: docs/configuration.md."]
    typer.echo(commented_yaml(resolved.model_dump(mode="json"), run_config_schema(), header), nl=False)


def schema() -> None:
    """Print the run config's JSON Schema: every field's type, constraints, default and description."""
    from pogrl.services.config.settings import run_config_schema

    typer.echo(json.dumps(run_config_schema(), indent=2))


def docs() -> None:
    """Print the Markdown reference of every config field (docs/configuration.md)."""
    typer.echo(reference(), nl=False)


def reference() -> str:
    """The text of docs/configuration.md, from the config models."""
    from pogrl.services.config.docs import markdown_reference
    from pogrl.services.config.presets import preset_rows
    from pogrl.services.config.settings import run_config_schema

    return markdown_reference(run_config_schema(), preset_rows())


def register(app: typer.Typer) -> None:
    """Add `pogrl config` (show, schema, docs)."""
    group = typer.Typer(add_completion=False, no_args_is_help=True,
                        help="Run configs: the resolved config, its JSON Schema, the field reference.")
    group.command("show")(show)
    group.command("schema")(schema)
    group.command("docs")(docs)
    app.add_typer(group, name="config")

