"""The history probe: how much of the state a task's partial view hides comes back from the history input.

Behaviour is a random policy or a run's trained policy acting on the partial view; the hidden
entries are fitted from the newest frame alone and from the whole history window (`recoverability`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from pogrl.actor.core import task_layout
from pogrl.actor.probe_rollout import RandomPolicy, collect
from pogrl.actor.robot.task_driver import TaskDriver
from pogrl.actor.tasks import Task
from pogrl.learner.recoverability import REGRESSORS, ProbeSettings, recoverability
from pogrl.policy.greedy import EvalPolicy
from pogrl.policy.history import HistoryLayout

INPUTS = ("frame", "history")  # the newest frame [flag, view, previous action]; the whole window


@dataclass(frozen=True)
class HiddenEntry:
    dim: int
    name: str
    std: float  # the entry's standard deviation over the probed steps: R^2 is relative to its spread
    r2: dict[str, float]  # "frame/linear", "frame/mlp", "history/linear", "history/mlp"


@dataclass(frozen=True)
class HistoryProbe:
    task: str
    behaviour: str  # "random" or the run directory whose policy acted
    history_length: int
    steps: int  # steps recorded
    hidden_steps: int  # of which the view hid something: the rows fitted and scored
    episodes: int
    mean_return: float
    entries: list[HiddenEntry]

    def mean_r2(self, column: str) -> float:
        values = [e.r2[column] for e in self.entries if not math.isnan(e.r2[column])]
        return float(np.mean(values)) if values else math.nan

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON: an R^2 that is undefined (a constant entry) is None."""
        data: dict[str, Any] = asdict(self) | {"mean_r2": {c: self.mean_r2(c) for c in columns()}}
        for scores in [entry["r2"] for entry in data["entries"]] + [data["mean_r2"]]:
            scores.update({c: None for c, value in scores.items() if math.isnan(value)})
        return data

    def markdown(self) -> str:
        head = (f"{self.task}, behaviour {self.behaviour}: {self.steps:,} steps in {self.episodes:,} episodes "
                f"(mean return {self.mean_return:.2f}), {self.hidden_steps:,} of them with something hidden; "
                f"history of {self.history_length} frames. Held-out R^2 over those steps of each hidden entry, "
                "from the newest partial frame and from the whole history.")
        header = "| hidden entry | std | " + " | ".join(c.replace("/", ", ") for c in columns()) + " |"
        lines = [head, "", header, "|---|---|" + "---|" * len(columns())]
        for entry in self.entries:
            scores = " | ".join(_r2(entry.r2[c]) for c in columns())
            lines.append(f"| {entry.name} | {entry.std:.3g} | {scores} |")
        lines.append("| mean | | " + " | ".join(_r2(self.mean_r2(c)) for c in columns()) + " |")
        return "\n".join(lines)


def columns() -> list[str]:
    return [f"{source}/{regressor}" for source in INPUTS for regressor in REGRESSORS]


def _r2(value: float) -> str:
    return "-" if math.isnan(value) else f"{value:.3f}"


def probe(task: Task, policy: EvalPolicy | None, layout: HistoryLayout | None, steps: int,
          settings: ProbeSettings, behaviour: str = "random", history_length: int = 4) -> HistoryProbe:
    """Play `steps` steps with `policy` (None: uniform random actions) and score the hidden entries.
    `layout` is the policy's input layout; None takes the task's with `history_length` frames."""
    layout = layout or task_layout(task, history_length)
    driver = TaskDriver(task)
    try:
        actor = policy or RandomPolicy(driver.action_space, settings.seed)
        data = collect(driver, actor, layout, steps, seed=settings.seed)
    finally:
        driver.close()
    recorded = len(data.full)
    data = data.rows(data.hidden_rows())
    hidden = data.hidden_dims()
    if not hidden:
        raise ValueError(f"task {task.task_id!r}: the partial view hid nothing in {recorded} steps")
    inputs = {"frame": data.history[:, : layout.frame_dim], "history": data.history}
    targets = data.full[:, list(hidden)]
    scores = recoverability(inputs, targets, data.episode, settings)
    spread = targets.std(axis=0)
    names = task.observation_names
    entries = [
        HiddenEntry(dim, names[dim] if dim < len(names) else f"dim {dim}", float(spread[i]),
                    {f"{source}/{regressor}": float(scores[source][regressor][i])
                     for source in INPUTS for regressor in REGRESSORS})
        for i, dim in enumerate(hidden)
    ]
    return HistoryProbe(task.task_id, behaviour, layout.length, recorded, len(data.full), data.episodes,
                        data.mean_return, entries)
