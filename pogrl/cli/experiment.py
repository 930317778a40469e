"""`pogrl experiment` (run a grid of runs) and `pogrl report` (tables and figures from one)."""

from __future__ import annotations

import signal
from pathlib import Path
from types import FrameType
from typing import Annotated

import typer


def register(app: typer.Typer) -> None:
    """Add the `experiment` and `report` commands to `app`."""
    app.command("experiment")(experiment)
    app.command("report")(report)


def _interrupt_on_signals() -> None:
    """SIGTERM stops the grid as Ctrl-C does (each child stopped in order), and SIGINT works even when
    the runner was started in the background, where the shell leaves SIGINT ignored."""

    def interrupt(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, interrupt)
    signal.signal(signal.SIGINT, signal.default_int_handler)


def experiment(
    config: Annotated[Path, typer.Argument(help="Grid config (YAML), e.g. experiments/quick-table2.yaml.")],
    out: Annotated[Path | None, typer.Option(help="Experiment directory (default: runs/experiments/NAME).")] = None,
    parallel: Annotated[int, typer.Option(min=1, help="Runs at the same time (each is its own processes).")] = 1,
    in_process: Annotated[bool, typer.Option(help="Run the cells one by one in this process.")] = False,
    resume: Annotated[bool, typer.Option(help="Continue incomplete runs from their checkpoints.")] = False,
    dry_run: Annotated[bool, typer.Option(help="Validate and list the cells; run nothing.")] = False,
    progress: Annotated[bool, typer.Option(help="Show a progress bar over the whole grid.")] = True,
    retries: Annotated[int, typer.Option(min=0, help="Start a failed cell again this many times.")] = 1,
    only: Annotated[list[str] | None, typer.Option(
        help="Run only the cells whose id (TASK/METHOD/seed-N, as --dry-run lists them) matches this shell "
             "pattern, e.g. 'hopper/*/seed-1'; repeat for more. The rest of the grid stays in the report.")] = None,
) -> None:
    """Run every cell of a grid config (task x algo x obs x seed x override); finished cells are skipped."""
    from pogrl.experiments import GridError, cell_state, expand, load_grid, run_grid, select

    try:
        grid = load_grid(config)
        every_cell = expand(grid)
        cells = select(every_cell, only or [])
    except GridError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(2) from error
    if in_process and parallel > 1:
        typer.echo("--in-process runs cells one after another: use --parallel 1 with it", err=True)
        raise typer.Exit(2)
    out = out or Path("runs") / "experiments" / grid.name
    if dry_run:
        steps = sum(c.config.steps for c in cells)
        typer.echo(f"{grid.name}: {len(cells)} cells, {steps:,} steps in all, into {out}")
        for cell in cells:
            state = cell_state(out / cell.path, cell.config, resume)
            typer.echo(f"  {state.value:6} {cell.cell_id}  steps={cell.config.steps}")
        return
    _interrupt_on_signals()
    try:
        result = run_grid(grid, cells, out, parallel=parallel, in_process=in_process, resume=resume, progress=progress,
                          retries=retries, listed=every_cell)
    except KeyboardInterrupt:
        typer.echo("interrupted; every run stopped (rerun the same command to continue)", err=True)
        raise typer.Exit(130) from None
    typer.echo(f"{grid.name}: {result.count('finished')} finished, {result.count('skipped')} already done, "
               f"{len(result.failed)} failed; results in {out}")
    for item in result.failed:
        typer.echo(f"failed: {item.cell.cell_id}: {item.detail}", err=True)
    if result.failed:
        raise typer.Exit(1)


def report(
    directory: Annotated[Path, typer.Argument(help="An experiment directory (pogrl experiment --out).")],
    out: Annotated[Path | None, typer.Option(help="Where tables and figures go (default: DIR/report).")] = None,
    figures: Annotated[bool, typer.Option(help="Draw learning-curve and sensitivity figures.")] = True,
    publish_to: Annotated[Path | None, typer.Option(
        "--publish", help="Also copy configs, summaries and thinned curves here (small enough to commit), "
                          "and write the report into it.")] = None,
) -> None:
    """Tables (Markdown, CSV) with mean ± s.e. over seeds beside the paper's numbers, and learning curves."""
    from pogrl.experiments.report import ReportError, write_report
    from pogrl.experiments.report.publish import publish

    try:
        written = publish(directory, publish_to) if publish_to else []
        source = publish_to or directory
        written += write_report(source, out or source / "report", figures=figures)
    except ReportError as error:
        typer.echo(str(error), err=True)
        raise typer.Exit(2) from error
    for path in written:
        typer.echo(str(path))
