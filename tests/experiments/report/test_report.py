"""`pogrl report` on a made-up experiment directory: table, paper numbers, missing seeds, figures."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest
import typer
import yaml
from typer.testing import CliRunner

from pogrl.actor.tasks.paper_results import PAPER_SEEDS, TABLE_II, paper_value
from pogrl.cli.experiment import register
from pogrl.experiments import CELLS_FILE
from pogrl.experiments.report import load_experiment, rows, write_report


def write_run(root: Path, task: str, method: str, seed: int, value: float, *, steps: int = 1000,
              discounted: bool = False, peer: str | None = None, n_mix: int | None = None,
              algo: str | None = None, obs: str | None = None) -> None:
    run_dir = root / task / method / f"seed-{seed}"
    run_dir.mkdir(parents=True)
    parts = method.split("-")
    summary: dict[str, object] = {"task": task, "algo": algo or parts[0], "obs": obs or parts[1], "steps": steps,
                                  "return_last40": value + 100}
    if discounted:
        summary["discounted_return_last40"] = value
    else:
        summary["return_last40"] = value
    if peer:
        summary["peer"] = peer
    (run_dir / "summary.json").write_text(json.dumps(summary))
    key = "discounted_return_last40" if discounted else "return_last40"
    lines = [json.dumps({"iteration": i, "global_samples": i * steps // 4, key: value * i / 4}) for i in range(1, 5)]
    (run_dir / "metrics.jsonl").write_text("\n".join(lines) + "\n")
    config: dict[str, object] = {"steps": steps, "obs": summary["obs"]}
    if n_mix:
        config["n_mix"] = n_mix
    (run_dir / "config.yaml").write_text(yaml.safe_dump(config))


@pytest.fixture
def experiment(tmp_path: Path) -> Path:
    root = tmp_path / "exp"
    cells = []
    for seed, value in enumerate([1.0, 2.0, 3.0, 6.0]):
        write_run(root, "hopper", "copos-guided", seed, value, n_mix=500)
        cells.append({"path": f"hopper/copos-guided/seed-{seed}", "task": "hopper", "algo": "copos", "obs": "guided",
                      "seed": seed, "override": None, "method": "copos-guided", "steps": 1000, "n_mix": 500})
    cells.append({"path": "hopper/copos-guided/seed-4", "task": "hopper", "algo": "copos", "obs": "guided",
                  "seed": 4, "override": None, "method": "copos-guided", "steps": 1000, "n_mix": 500})
    for seed, value in enumerate([8.0, 10.0]):
        write_run(root, "rocksample-4-4", "trpo-partial", seed, value, steps=3_000_000, discounted=True)
    for seed in range(2):
        write_run(root, "hopper", "sb3-ppo-partial", seed, 5.0 + seed, peer="sb3", algo="ppo", obs="partial")
    for frac, n_mix in (("nmix25", 250), ("nmix100", 1000)):
        for seed in range(2):
            write_run(root, "hopper", f"copos-guided-{frac}", seed, float(seed + n_mix / 100), n_mix=n_mix)
    (root / CELLS_FILE).write_text(json.dumps({"name": "demo", "cells": cells}))
    return root


def test_rows_have_mean_se_missing_seeds_budget_and_paper(experiment: Path) -> None:
    table = {(r.group.task, r.group.method): r for r in rows(load_experiment(experiment))}
    guided = table[("hopper", "copos-guided")]
    assert guided.stat.mean == pytest.approx(3.0)
    assert guided.stat.n == 4
    assert guided.group.missing_seeds == [4]
    assert guided.paper == TABLE_II["hopper"][("copos", "guided")] == 2219.61
    assert guided.short_of_budget
    assert guided.short_of_seeds
    notes = guided.notes()
    assert "missing seeds: 4" in notes
    assert f"4 of the paper's {PAPER_SEEDS} seeds" in notes
    assert "1,000 steps < paper's 1,000,000" in notes
    rock = table[("rocksample-4-4", "trpo-partial")]
    assert rock.stat.mean == pytest.approx(9.0)  # the discounted return, not return_last40
    assert rock.paper == 8.57
    assert not rock.short_of_budget
    peer = table[("hopper", "sb3-ppo-partial")]
    assert peer.group.peer == "sb3"
    assert peer.label == "SB3 PPO"
    assert peer.paper == paper_value("hopper", "ppo", "partial")
    nmix25 = table[("hopper", "copos-guided-nmix25")]
    assert nmix25.group.n_mix == 250
    assert "N_MIX 250; the paper's number is at N_MIX = half the steps" in nmix25.notes()


def test_guided_rows_follow_n_mix_not_the_spelling_of_their_names(experiment: Path) -> None:
    guided = [r.group.method for r in rows(load_experiment(experiment))
              if (r.group.task, r.group.algo, r.group.obs) == ("hopper", "copos", "guided")]
    assert guided == ["copos-guided-nmix25", "copos-guided", "copos-guided-nmix100"]  # N_MIX 250, 500, 1000


def test_an_override_at_the_papers_n_mix_does_not_point_at_the_paper_for_it(tmp_path: Path) -> None:
    write_run(tmp_path, "hopper", "sac-guided-insert", 0, 1.0, n_mix=500)  # steps 1000: half, as the paper's
    (row,) = rows(load_experiment(tmp_path))
    assert row.group.override == "insert"
    assert "N_MIX 500" in row.notes()
    assert "the paper's number is at" not in row.notes()


def test_report_writes_markdown_csv_and_figures(experiment: Path, tmp_path: Path) -> None:
    written = write_report(experiment, tmp_path / "out")
    names = {p.name for p in written}
    assert {"demo.md", "demo.csv", "curves-hopper.png", "curves-rocksample-4-4.png",
            "sensitivity-hopper-copos.png"} <= names
    md = (tmp_path / "out" / "demo.md").read_text()
    assert "| hopper | COPOS-guided | 4/5 | 1,000 | 3.00 ± 1.08 | 2219.61 |" in md
    assert "SB3 PPO" in md
    records = list(csv.DictReader(io.StringIO((tmp_path / "out" / "demo.csv").read_text())))
    rock = next(r for r in records if r["task"] == "rocksample-4-4")
    assert rock["metric"] == "discounted_return_last40"
    assert float(rock["mean"]) == pytest.approx(9.0)
    assert all((tmp_path / "out" / n).stat().st_size > 1000 for n in names if n.endswith(".png"))


def test_cli_report_and_experiment_commands(experiment: Path, tmp_path: Path) -> None:
    app = typer.Typer()
    register(app)
    runner = CliRunner()
    result = runner.invoke(app, ["report", str(experiment), "--out", str(tmp_path / "r"), "--no-figures"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "r" / "demo.md").exists()
    assert runner.invoke(app, ["report", str(tmp_path / "nothing")]).exit_code == 2

    grid = tmp_path / "grid.yaml"
    grid.write_text(yaml.safe_dump({"name": "g", "base": {"steps": 100},
                                    "axes": {"tasks": ["cartpole"], "algos": ["ppo"], "obs": ["full"], "seeds": 2}}))
    result = runner.invoke(app, ["experiment", str(grid), "--out", str(tmp_path / "g"), "--dry-run"])
    assert result.exit_code == 0, result.output
    assert "2 cells" in result.output
    assert "cartpole/ppo-full/seed-1" in result.output
    grid.write_text(yaml.safe_dump({"name": "g", "base": {"steps": 0},
                                    "axes": {"tasks": ["cartpole"], "algos": ["ppo"], "obs": ["full"]}}))
    result = runner.invoke(app, ["experiment", str(grid), "--dry-run"])
    assert result.exit_code == 2
    assert "cell cartpole/ppo-full/seed-0" in result.output
    assert "steps" in result.output


def test_sensitivity_figure_takes_the_partial_baseline_of_its_own_algorithm(experiment: Path) -> None:
    from pogrl.experiments.report.figures import _partial_baseline

    loaded = load_experiment(experiment)
    assert _partial_baseline(loaded, "hopper", "copos") is None  # only SB3's PPO ran partial: not a baseline
    for seed, value in enumerate([0.5, 1.5]):
        write_run(experiment, "hopper", "copos-partial", seed, value)
    baseline = _partial_baseline(load_experiment(experiment), "hopper", "copos")
    assert baseline is not None
    assert (baseline.method, len(baseline.finished)) == ("copos-partial", 2)
    assert _partial_baseline(load_experiment(experiment), "hopper", "trpo") is None
