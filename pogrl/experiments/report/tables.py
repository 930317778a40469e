"""The results table: mean ± s.e. over seeds per task and method, the paper's number beside it."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass

from pogrl.actor.tasks.paper_results import PAPER_SEEDS, paper_label, paper_steps, paper_value
from pogrl.experiments.report.collect import Experiment, Group
from pogrl.experiments.report.comparison import markdown_section
from pogrl.experiments.report.stats import MeanSE, mean_se
from pogrl.scheduler import default_n_mix


@dataclass(frozen=True)
class Row:
    group: Group
    stat: MeanSE
    paper: float | None
    paper_steps: int | None

    @property
    def label(self) -> str:
        g = self.group
        name = paper_label(g.algo, g.obs)
        if g.peer:
            name = f"{g.peer.upper()} {name}"
        return name + (f" [{g.override}]" if g.override else "")

    @property
    def seeds_expected(self) -> int:
        return len(self.group.runs)

    @property
    def short_of_budget(self) -> bool:
        steps = self.group.steps
        return self.paper_steps is not None and steps is not None and steps < self.paper_steps

    @property
    def short_of_seeds(self) -> bool:
        return self.stat.n < PAPER_SEEDS

    def notes(self) -> str:
        parts = []
        missing = self.group.missing_seeds
        if missing:
            parts.append(f"missing seeds: {', '.join(map(str, missing))}")
        if self.short_of_seeds:
            parts.append(f"{self.stat.n} of the paper's {PAPER_SEEDS} seeds")
        if self.short_of_budget:
            parts.append(f"{self.group.steps:,} steps < paper's {self.paper_steps:,}")
        if self.group.n_mix is not None and self.group.override:
            moved = self.group.steps is not None and self.group.n_mix != default_n_mix(self.group.steps)
            parts.append(f"N_MIX {self.group.n_mix:,}" + ("; the paper's number is at N_MIX = half the steps"
                                                          if moved and self.paper is not None else ""))
        if self.group.peer:
            parts.append(f"peer ({self.group.peer})")
        return "; ".join(parts)


def rows(experiment: Experiment) -> list[Row]:
    out = []
    for group in experiment.groups:
        stat = mean_se([v for r in group.finished if (v := r.value) is not None])
        out.append(Row(group, stat, paper_value(group.task, group.algo, group.obs),
                       paper_steps(group.task, group.obs)))
    # N_MIX orders a method's guided variants numerically (nmix25 before nmix100), as the sensitivity figure does
    return sorted(out, key=lambda r: (r.group.task, r.group.peer or "", r.group.algo, r.group.obs,
                                      r.group.n_mix or 0, r.group.method))


def _number(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def markdown(experiment: Experiment, table: list[Row]) -> str:
    lines = [
        f"# {experiment.name}",
        "",
        "Mean over seeds of each run's mean return over its last 40 training episodes, ± standard error "
        "(RockSample: the average discounted return, discount 0.95), beside the paper's number "
        f"(Weigand et al., Tables I/II, {PAPER_SEEDS} seeds). Notes flag rows short of the paper's budget or seeds.",
        "",
        "| task | method | seeds | steps | mean ± s.e. | paper | notes |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in table:
        g = row.group
        steps = f"{g.steps:,}" if g.steps is not None else "-"
        lines.append(f"| {g.task} | {row.label} | {row.stat.n}/{row.seeds_expected} | {steps} | "
                     f"{row.stat.format()} | {_number(row.paper)} | {row.notes()} |")
    return "\n".join(lines + markdown_section(table)) + "\n"


CSV_FIELDS = ["task", "method", "label", "algo", "obs", "override", "peer", "metric", "seeds", "seeds_expected",
              "missing_seeds", "steps", "paper_steps", "n_mix", "mean", "se", "paper", "short_of_budget",
              "short_of_seeds"]


def csv_text(table: list[Row]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CSV_FIELDS, lineterminator="\n")
    writer.writeheader()
    for row in table:
        g = row.group
        writer.writerow({
            "task": g.task, "method": g.method, "label": row.label, "algo": g.algo, "obs": g.obs,
            "override": g.override or "", "peer": g.peer or "",
            "metric": "discounted_return_last40" if g.discounted else "return_last40",
            "seeds": row.stat.n, "seeds_expected": row.seeds_expected,
            "missing_seeds": " ".join(map(str, g.missing_seeds)), "steps": g.steps or "",
            "paper_steps": row.paper_steps or "", "n_mix": g.n_mix or "",
            "mean": "" if row.stat.mean is None else repr(row.stat.mean),
            "se": "" if row.stat.se is None else repr(row.stat.se),
            "paper": "" if row.paper is None else row.paper,
            "short_of_budget": row.short_of_budget, "short_of_seeds": row.short_of_seeds,
        })
    return buffer.getvalue()
