"""Copy an experiment's results into a directory small enough to commit, that `pogrl report` still reads.

Per finished run: its resolved config.yaml, its summary.json and a thinned metrics.jsonl (every
`every`-th learner iteration plus the last, only the curve's fields); cells.json of the grid.
Checkpoints, policies and logs stay behind. A seed directory already in the destination, under one
of the source's tasks, that is not a finished run of the source any more is removed, so the
published report counts exactly the source's runs.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from pogrl.experiments.grid import CELLS_FILE
from pogrl.experiments.report.collect import load_experiment
from pogrl.learner.artifacts import METRICS_FILE, SUMMARY_FILE

CURVE_FIELDS = ("iteration", "global_samples", "mix/p_partial", "return_last40", "discounted_return_last40",
                "policy/entropy", "policy/kl")


def thin_metrics(lines: list[str], every: int) -> list[str]:
    """Every `every`-th parseable record and the last one, keeping only CURVE_FIELDS.

    Records that all carry an integer iteration are kept by it (iterations 1, 1 + every, ...), so
    thinning a thinned file changes nothing: a published run copied back into runs/ and published
    again keeps its curve.
    """
    records = []
    for line in lines:
        try:
            record = json.loads(line)
        except ValueError:
            continue
        if isinstance(record, dict):
            records.append(record)
    iterations = [r.get("iteration") for r in records]
    if all(isinstance(i, int) and not isinstance(i, bool) for i in iterations):
        keys = [int(i) - 1 for i in iterations]  # type: ignore[arg-type]
    else:
        keys = list(range(len(records)))
    last = len(records) - 1
    kept = [r for i, (r, key) in enumerate(zip(records, keys, strict=True)) if key % every == 0 or i == last]
    return [json.dumps({k: r[k] for k in CURVE_FIELDS if k in r}) for r in kept]


def publish(directory: Path, dest: Path, every: int = 10) -> list[Path]:
    """Finished runs of `directory` into `dest` (same layout); returns the files written."""
    if every < 1:
        raise ValueError(f"every must be at least 1, got {every}")
    experiment = load_experiment(directory)
    written: list[Path] = []
    finished = [run.path.relative_to(directory) for group in experiment.groups for run in group.finished]
    for stale in _seed_directories(dest, {path.parts[0] for path in finished}) - {dest / p for p in finished}:
        shutil.rmtree(stale)
    if (directory / CELLS_FILE).is_file():
        dest.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(directory / CELLS_FILE, dest / CELLS_FILE)
        written.append(dest / CELLS_FILE)
    for group in experiment.groups:
        for run in group.finished:
            target = dest / run.path.relative_to(directory)
            target.mkdir(parents=True, exist_ok=True)
            for name in ("config.yaml", SUMMARY_FILE):
                if (run.path / name).is_file():
                    shutil.copyfile(run.path / name, target / name)
                    written.append(target / name)
            metrics = run.path / METRICS_FILE
            if metrics.is_file():
                thinned = thin_metrics(metrics.read_text().splitlines(), every)
                (target / METRICS_FILE).write_text("".join(line + "\n" for line in thinned))
                written.append(target / METRICS_FILE)
    return written


def _seed_directories(root: Path, tasks: set[str]) -> set[Path]:
    """Published runs (TASK/METHOD/seed-N) under root for the source's own tasks only: whatever else
    lives in root (another experiment's tasks, the report) is not this publish's to remove."""
    return {path for task in tasks for path in (root / task).glob("*/seed-*") if path.is_dir()}
