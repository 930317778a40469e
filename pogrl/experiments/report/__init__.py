"""`pogrl report`: the paper's metric over seeds, tables beside the paper's numbers, learning curves."""

from __future__ import annotations

from pathlib import Path

from pogrl.experiments.report.collect import Experiment, Group, ReportError, Run, load_experiment
from pogrl.experiments.report.stats import Curve, MeanSE, bootstrap_ci, mean_curve, mean_se
from pogrl.experiments.report.tables import Row, csv_text, markdown, rows


def write_report(directory: Path, out: Path, figures: bool = True) -> list[Path]:
    """DIR's table as NAME.md and NAME.csv, and (figures) curves-TASK.png and sensitivity-*.png, into `out`."""
    experiment = load_experiment(directory)
    out.mkdir(parents=True, exist_ok=True)
    table = rows(experiment)
    md, csv_path = out / f"{experiment.name}.md", out / f"{experiment.name}.csv"
    md.write_text(markdown(experiment, table))
    csv_path.write_text(csv_text(table))
    written = [md, csv_path]
    if figures:
        from pogrl.experiments.report.figures import learning_curves, sensitivity

        written += learning_curves(experiment, out, table)
        written += sensitivity(experiment, out)
    return written


__all__ = [
    "Curve", "Experiment", "Group", "MeanSE", "ReportError", "Row", "Run", "bootstrap_ci", "csv_text",
    "load_experiment", "markdown", "mean_curve", "mean_se", "rows", "write_report",
]
