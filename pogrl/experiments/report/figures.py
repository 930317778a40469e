"""Learning curves per task and the mixing-rate sensitivity figure (matplotlib, headless "Agg")."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # headless: no display, files only

import matplotlib.pyplot as plt
import numpy as np

from pogrl.experiments.report.collect import Experiment, Group
from pogrl.experiments.report.stats import Curve, mean_curve, mean_se
from pogrl.experiments.report.tables import Row

LINESTYLE = {"full": ":", "partial": "--", "guided": "-"}


def group_curve(group: Group, points: int = 100) -> Curve | None:
    return mean_curve([r.curve() for r in group.finished], points=points)


def _colours(groups: list[Group]) -> dict[str, Any]:
    """One colour per method (algo/obs/override/peer), stable across the figures of one report."""
    methods = sorted({g.method for g in groups})
    cmap = plt.get_cmap("tab10" if len(methods) <= 10 else "tab20")
    return {m: cmap(i % cmap.N) for i, m in enumerate(methods)}


def _ylabel(groups: list[Group]) -> str:
    discounted = any(g.discounted for g in groups)
    return ("discounted return" if discounted else "return") + ", mean of the last 40 episodes"


def _mark_n_mix(ax: Any, curve: Curve, n_mix: int, colour: Any) -> None:
    """The N_MIX point: where p_partial reaches 1, on the curve and as a vertical line."""
    ax.axvline(n_mix, color=colour, linestyle=":", linewidth=0.8, alpha=0.7)
    if curve.x[0] <= n_mix <= curve.x[-1]:
        ax.plot([n_mix], [float(np.interp(n_mix, curve.x, curve.mean))], marker="o", color=colour, markersize=6,
                markeredgecolor="black")


def learning_curves(experiment: Experiment, out: Path, rows: list[Row]) -> list[Path]:
    """One figure per task: every method's mean curve over seeds with its bootstrapped 95% band."""
    colours = _colours(experiment.groups)
    paper = {(r.group.task, r.group.method): r.paper for r in rows}
    written = []
    for task in experiment.tasks():
        groups = [g for g in experiment.groups if g.task == task]
        fig, ax = plt.subplots(figsize=(7.5, 4.5))
        drawn = 0
        for group in groups:
            curve = group_curve(group)
            if curve is None:
                continue
            colour = colours[group.method]
            style = LINESTYLE.get(group.obs, "-")
            label = f"{group.method} (n={curve.n})"
            ax.plot(curve.x, curve.mean, color=colour, linestyle=style, label=label,
                    linewidth=1.2 if group.peer else 1.8)
            ax.fill_between(curve.x, curve.low, curve.high, color=colour, alpha=0.2, linewidth=0)
            if group.obs == "guided" and group.n_mix is not None:
                _mark_n_mix(ax, curve, group.n_mix, colour)
            value = paper.get((task, group.method))
            if value is not None:
                ax.axhline(value, color=colour, linestyle="-.", linewidth=0.7, alpha=0.6)
            drawn += 1
        if drawn == 0:
            plt.close(fig)
            continue
        ax.set_title(f"{experiment.name}: {task}  (band: bootstrapped 95% CI; o: N_MIX; -.: paper)", fontsize=9)
        ax.set_xlabel("environment steps (global samples)")
        ax.set_ylabel(_ylabel(groups))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
        fig.tight_layout()
        path = out / f"curves-{task}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)
    return written


def _partial_baseline(experiment: Experiment, task: str, algo: str) -> Group | None:
    """The same algorithm on the partial view alone (the paper's comparison in its N_MIX figure), if it ran."""
    for group in experiment.groups:
        if (group.task, group.algo, group.obs, group.peer) == (task, algo, "partial", None) and group.finished:
            return group
    return None


def _draw_baseline(left: Any, right: Any, baseline: Group) -> None:
    curve = group_curve(baseline)
    if curve is not None:
        left.plot(curve.x, curve.mean, color="grey", linestyle="--", label=f"{baseline.method} (n={curve.n})")
        left.fill_between(curve.x, curve.low, curve.high, color="grey", alpha=0.15, linewidth=0)
    stat = mean_se([v for r in baseline.finished if (v := r.value) is not None])
    if stat.mean is not None:
        right.axhline(stat.mean, color="grey", linestyle="--", label=f"{baseline.method}, mean ± s.e.")
        if stat.se:
            right.axhspan(stat.mean - stat.se, stat.mean + stat.se, color="grey", alpha=0.15, linewidth=0)
        right.legend(fontsize=7)


def sensitivity(experiment: Experiment, out: Path) -> list[Path]:
    """Per task and algorithm with guided runs at two or more N_MIX: curves and final value against N_MIX.

    The same algorithm on the partial view alone, where the experiment ran it, is drawn beside them.
    """
    by_key: dict[tuple[str, str, str | None], list[Group]] = defaultdict(list)
    for group in experiment.groups:
        if group.obs == "guided" and group.n_mix is not None and group.finished:
            by_key[(group.task, group.algo, group.peer)].append(group)
    written = []
    for (task, algo, _), groups in sorted(by_key.items(), key=lambda item: (item[0][0], item[0][1])):
        if len({g.n_mix for g in groups}) < 2:
            continue
        groups = sorted(groups, key=lambda g: g.n_mix or 0)
        fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
        cmap = plt.get_cmap("viridis")
        xs, means, errors = [], [], []
        for i, group in enumerate(groups):
            colour = cmap(i / max(1, len(groups) - 1))
            steps = group.steps or 1
            fraction = (group.n_mix or 0) / steps
            curve = group_curve(group)
            if curve is not None:
                label = f"N_MIX={group.n_mix:,} ({fraction:.0%}, n={curve.n})"
                left.plot(curve.x, curve.mean, color=colour, label=label)
                left.fill_between(curve.x, curve.low, curve.high, color=colour, alpha=0.2, linewidth=0)
                _mark_n_mix(left, curve, group.n_mix or 0, colour)
            stat = mean_se([v for r in group.finished if (v := r.value) is not None])
            if stat.mean is not None:
                xs.append(fraction)
                means.append(stat.mean)
                errors.append(stat.se or 0.0)
        baseline = _partial_baseline(experiment, task, algo)
        if baseline is not None:
            _draw_baseline(left, right, baseline)
        left.set_xlabel("environment steps (global samples)")
        left.set_ylabel(_ylabel(groups))
        left.set_title(f"{task}, {algo}-guided: learning curves per N_MIX", fontsize=9)
        left.legend(fontsize=7)
        left.grid(alpha=0.3)
        right.errorbar(xs, means, yerr=errors, marker="o", capsize=3)
        right.set_xlabel("N_MIX / steps")
        right.set_ylabel("final value, mean ± s.e. over seeds")
        right.set_title("sensitivity to the mixing rate", fontsize=9)
        right.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"sensitivity-{task}-{algo}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)
    return written
