"""Read an experiment directory: the expected cells (cells.json) and every run's summary and metrics.

Layout: DIR/TASK/METHOD/seed-N/{summary.json, metrics.jsonl, config.yaml}, METHOD being
algo-obs[-override] for pogrl runs; peers (benchmarks/peers_sb3.py) write the same layout with
`"peer"` in their summary and are shown as rows of their own.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from pogrl.actor.tasks.paper_results import DISCOUNTED_TASKS
from pogrl.experiments.grid import CELLS_FILE
from pogrl.learner.artifacts import METRICS_FILE, SUMMARY_FILE
from pogrl.scheduler import default_n_mix

SEED_DIR = re.compile(r"^seed-(\d+)$")


class ReportError(ValueError):
    """A directory that holds no experiment."""


@dataclass
class Run:
    path: Path
    task: str
    method: str
    algo: str
    obs: str
    seed: int
    override: str | None = None
    peer: str | None = None  # e.g. "sb3" for a peer library's run
    steps: int | None = None  # the run's budget
    n_mix: int | None = None  # guided: samples until p_partial is 1
    summary: dict[str, Any] | None = None  # None: not finished

    @property
    def discounted(self) -> bool:
        reported = self.summary is not None and "discounted_return_last40" in self.summary
        return self.task in DISCOUNTED_TASKS or reported

    @property
    def metric_key(self) -> str:
        return "discounted_return_last40" if self.discounted else "return_last40"

    @property
    def value(self) -> float | None:
        """The paper's per-seed number: (discounted) mean return of the last 40 episodes."""
        if self.summary is None:
            return None
        value = self.summary.get(self.metric_key)
        return float(value) if isinstance(value, int | float) else None

    def curve(self) -> tuple[np.ndarray, np.ndarray]:
        """(global_samples, metric) per learner iteration from metrics.jsonl; empty when none."""
        xs, ys = [], []
        try:
            lines = (self.path / METRICS_FILE).read_text().splitlines()
        except OSError:
            lines = []
        for line in lines:
            try:
                record = json.loads(line)
            except ValueError:
                continue
            x, y = record.get("global_samples"), record.get(self.metric_key)
            if isinstance(x, int | float) and isinstance(y, int | float):
                xs.append(float(x))
                ys.append(float(y))
        return np.asarray(xs), np.asarray(ys)


@dataclass
class Group:
    """One row of the table: a method on a task, over its seeds."""

    task: str
    method: str
    algo: str
    obs: str
    override: str | None
    peer: str | None
    runs: list[Run] = field(default_factory=list)

    @property
    def finished(self) -> list[Run]:
        return [r for r in self.runs if r.summary is not None]

    @property
    def missing_seeds(self) -> list[int]:
        return sorted(r.seed for r in self.runs if r.summary is None)

    @property
    def steps(self) -> int | None:
        values = [r.steps for r in self.runs if r.steps is not None]
        return min(values) if values else None

    @property
    def n_mix(self) -> int | None:
        values = {r.n_mix for r in self.runs if r.n_mix is not None}
        return min(values) if values else None

    @property
    def discounted(self) -> bool:
        return any(r.discounted for r in self.runs)


@dataclass
class Experiment:
    directory: Path
    name: str
    groups: list[Group]

    def tasks(self) -> list[str]:
        return sorted({g.task for g in self.groups})


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _parse_method(method: str) -> tuple[str, str, str | None]:
    """algo-obs[-override] -> (algo, obs, override); algos may hold dashes (ppo-lstm, sb3-ppo)."""
    for obs in ("full", "partial", "guided"):
        marker = f"-{obs}"
        index = method.find(marker)
        while index >= 0:
            end = index + len(marker)
            if end == len(method) or method[end] == "-":
                return method[:index], obs, method[end + 1:] or None
            index = method.find(marker, index + 1)
    return method, "", None


def _n_mix_of(run_dir: Path, summary: dict[str, Any] | None) -> tuple[int | None, int | None]:
    """(steps, n_mix) from the run's config.yaml (n_mix defaults to half the steps for guided runs)."""
    try:
        config = yaml.safe_load((run_dir / "config.yaml").read_text()) or {}
    except (OSError, yaml.YAMLError):
        config = {}
    steps = config.get("steps", (summary or {}).get("steps"))
    obs = config.get("obs", (summary or {}).get("obs"))
    n_mix = config.get("n_mix")
    if obs == "guided" and n_mix is None and isinstance(steps, int):
        n_mix = default_n_mix(steps)
    return (steps if isinstance(steps, int) else None), (n_mix if isinstance(n_mix, int) else None)


def load_experiment(directory: Path) -> Experiment:
    """Every expected cell (from cells.json) and every run found on disk, grouped per task and method."""
    if not directory.is_dir():
        raise ReportError(f"{directory} is not a directory")
    runs: dict[Path, Run] = {}
    cells = _read_json(directory / CELLS_FILE)
    name = str(cells.get("name")) if cells and cells.get("name") else directory.name
    for record in (cells or {}).get("cells", []):
        path = directory / record["path"]
        runs[path] = Run(path, record["task"], record["method"], record["algo"], record["obs"], int(record["seed"]),
                         record.get("override"), None, record.get("steps"), record.get("n_mix"))
    for summary_path in sorted(directory.glob(f"*/*/seed-*/{SUMMARY_FILE}")):
        run_dir = summary_path.parent
        match = SEED_DIR.match(run_dir.name)
        if match is None:  # seed-N.stale-K: set aside by the runner
            continue
        summary = _read_json(summary_path)
        if summary is None:
            continue
        run = runs.get(run_dir)
        if run is None:
            method = run_dir.parent.name
            algo, obs, override = _parse_method(method)
            steps, n_mix = _n_mix_of(run_dir, summary)
            run = Run(run_dir, run_dir.parent.parent.name, method, str(summary.get("algo", algo)),
                      str(summary.get("obs", obs)), int(match.group(1)), override, summary.get("peer"), steps, n_mix)
            runs[run_dir] = run
        run.summary = summary
        run.peer = summary.get("peer", run.peer)
    if not runs:
        raise ReportError(f"{directory} holds no {CELLS_FILE} and no */*/seed-*/{SUMMARY_FILE}")
    groups: dict[tuple[str, str], Group] = {}
    for run in sorted(runs.values(), key=lambda r: (r.task, r.method, r.seed)):
        key = (run.task, run.method)
        if key not in groups:
            groups[key] = Group(run.task, run.method, run.algo, run.obs, run.override, run.peer)
        groups[key].runs.append(run)
    return Experiment(directory, name, list(groups.values()))
