"""The line `pogrl train` ends with: the run's return beside the task's baselines and the paper's number."""

from __future__ import annotations

from typing import Any

from pogrl.actor.tasks.paper_results import paper_label, paper_value
from pogrl.services.config.settings import RunConfig


def result_line(config: RunConfig, summary: dict[str, Any]) -> str:
    discounted = summary.get("discounted_return_last40") is not None
    metric = "discounted_return_last40" if discounted else "return_last40"
    value = summary.get(metric)
    view = "partial view" if summary.get("p_partial_final") == 1.0 else "full view" if config.obs == "full" else "mixed"
    parts = [f"{metric} {'-' if value is None else f'{value:.2f}'} ({view}, last 40 training episodes)"]
    parts += [f"{name} {baseline:.2f}" for name, baseline in config.make_task().baselines]
    paper = paper_value(config.task, config.algo, config.obs)
    if paper is not None:
        parts.append(f"paper {paper_label(config.algo, config.obs)} {paper:.2f}")
    return "result: " + "; ".join(parts)
