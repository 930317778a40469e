"""`pogrl probe`: how much of the hidden state a task's history input recovers."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer


def register(app: typer.Typer) -> None:
    """Add the `probe` command to `app`."""
    app.command("probe")(probe)


def probe(
    task: Annotated[str | None, typer.Option(help="Task id, acted on by uniform random actions.")] = None,
    mask: Annotated[str | None, typer.Option(help="With --task: dims zeroed in the partial view, e.g. 1,3.")] = None,
    run_dir: Annotated[Path | None, typer.Option(
        help="A run directory instead: its task, and its trained policy acting on the partial view.")] = None,
    steps: Annotated[int, typer.Option(min=1, help="Steps to record (whole episodes).")] = 20_000,
    history: Annotated[int, typer.Option(min=1, help="Frames in the history (random behaviour only).")] = 4,
    stochastic: Annotated[bool, typer.Option(help="A run's policy samples its actions, as in training.")] = True,
    epochs: Annotated[int, typer.Option(min=1, help="MLP training epochs.")] = 40,
    seed: Annotated[int, typer.Option(help="Seeds episodes, actions and the fits.")] = 0,
    torch_threads: Annotated[int, typer.Option(min=1, help="Threads for the MLP fits, as a run's torch_threads.")]
    = 1,
    out: Annotated[Path | None, typer.Option(help="Also write the result as JSON here.")] = None,
) -> None:
    """Fit the entries the partial view hides from the newest partial frame and from the whole history
    (ridge regression and an MLP, scored on held-out episodes) and print R^2 per entry as Markdown."""
    import torch

    from pogrl.actor.tasks import make_task
    from pogrl.cli.policy import run_config, run_task_and_policy
    from pogrl.experiments.report.history_probe import probe as run_probe
    from pogrl.learner.recoverability import ProbeSettings
    from pogrl.policy.greedy import eval_policy

    if (task is None) == (run_dir is None):
        typer.echo("give exactly one of --task and --run-dir", err=True)
        raise typer.Exit(2)
    if mask is not None and run_dir is not None:
        typer.echo("--mask goes with --task; a run's view comes from its config", err=True)
        raise typer.Exit(2)
    torch.set_num_threads(torch_threads)
    settings = ProbeSettings(epochs=epochs, seed=seed)
    try:
        if run_dir is not None:
            the_task, saved = run_task_and_policy(run_config(run_dir), run_dir)
            result = run_probe(the_task, eval_policy(saved, stochastic, seed), saved.layout, steps, settings,
                               behaviour=str(run_dir))
        elif task is not None:
            result = run_probe(make_task(task, mask), None, None, steps, settings, history_length=history)
    except ValueError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(2) from error
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(result.as_dict(), indent=2) + "\n")
    typer.echo(result.markdown())
