"""`python -m pogrl.services.experiment CONFIG ...`: `pogrl experiment` without the main CLI."""

from __future__ import annotations

import sys

import typer

from pogrl.services.cli_experiment import register

app = typer.Typer(add_completion=False, no_args_is_help=True)
register(app)

if __name__ == "__main__":
    app(args=["experiment", *sys.argv[1:]], prog_name="python -m pogrl.services.experiment")
