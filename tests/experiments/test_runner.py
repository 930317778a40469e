"""The grid runner: skips finished cells, reruns incomplete ones (or resumes them), runs real cells."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import typer
import yaml

from pogrl.experiments import CELLS_FILE, CellState, GridError, cell_state, expand, parse_grid, run_grid, select
from pogrl.services.config.settings import RunConfig

TINY = {"steps": 200, "actors": 1, "envs_per_actor": 2, "chunk_rows": 16, "mixing_interval_s": 0.05,
        "ppo": {"batch_steps": 64, "minibatches": 2, "epochs": 1}}


def tiny_grid(seeds: int = 2, **base: Any) -> dict[str, Any]:
    return {"name": "tiny", "base": {**TINY, **base},
            "axes": {"tasks": ["cartpole"], "algos": ["ppo"], "obs": ["guided"], "seeds": seeds}}


class FakeTrain:
    """Stands in for train_in_process: records calls, writes what a finished run writes, can crash."""

    def __init__(self, crash: set[int] | None = None) -> None:
        self.calls: list[tuple[int, bool]] = []
        self.crash = crash or set()

    def __call__(self, config: RunConfig, run_dir: Path, resume: bool) -> dict[str, Any]:
        self.calls.append((config.seed, resume))
        (run_dir / "metrics.jsonl").open("a").write(json.dumps({"iteration": 1, "global_samples": 100}) + "\n")
        (run_dir / "checkpoint.pt").write_bytes(b"x")
        if config.seed in self.crash:
            raise RuntimeError("learner died")
        summary = {"task": config.task, "algo": config.algo, "obs": config.obs, "return_last40": 1.0 + config.seed}
        (run_dir / "summary.json").write_text(json.dumps(summary))
        return summary


def test_finished_cells_are_skipped_and_crashed_ones_rerun(tmp_path: Path) -> None:
    grid = parse_grid(tiny_grid(seeds=3))
    cells = expand(grid)
    fake = FakeTrain(crash={1})
    result = run_grid(grid, cells, tmp_path, progress=False, run_cell=fake, retries=0)
    assert [r.status for r in result.results] == ["finished", "failed", "finished"]
    assert "learner died" in result.failed[0].detail
    assert fake.calls == [(0, False), (1, False), (2, False)]
    assert json.loads((tmp_path / CELLS_FILE).read_text())["cells"][1]["path"] == "cartpole/ppo-guided/seed-1"

    again = FakeTrain()
    result = run_grid(grid, cells, tmp_path, progress=False, run_cell=again)
    assert again.calls == [(1, False)]  # only the crashed one, from scratch
    assert [r.status for r in result.results] == ["skipped", "finished", "skipped"]
    lines = (tmp_path / "cartpole/ppo-guided/seed-1/metrics.jsonl").read_text().splitlines()
    assert len(lines) == 1  # the crashed run's metrics were wiped, not appended to


def test_resume_continues_an_incomplete_cell_from_its_checkpoint(tmp_path: Path) -> None:
    grid = parse_grid(tiny_grid(seeds=1))
    cells = expand(grid)
    run_grid(grid, cells, tmp_path, progress=False, run_cell=FakeTrain(crash={0}), retries=0)
    run_dir = tmp_path / cells[0].path
    assert cell_state(run_dir, cells[0].config, resume=True) is CellState.RESUME
    assert cell_state(run_dir, cells[0].config, resume=False) is CellState.FRESH
    fake = FakeTrain()
    run_grid(grid, cells, tmp_path, resume=True, progress=False, run_cell=fake)
    assert fake.calls == [(0, True)]
    assert len((run_dir / "metrics.jsonl").read_text().splitlines()) == 2  # kept and continued


def test_an_incomplete_sac_cell_resumes_only_with_its_replay_saved(tmp_path: Path) -> None:
    sac = {"tasks": ["gym:Pendulum-v1"], "algos": ["sac"], "obs": ["partial"], "seeds": 1}
    for every, saved, expected in [(0, False, CellState.RESTART), (5, False, CellState.RESTART),
                                   (5, True, CellState.RESUME)]:
        grid = parse_grid({"name": f"sac-{every}", "base": {"steps": 200, "sac": {"replay_checkpoint_every": every}},
                           "axes": sac})
        (cell,) = expand(grid, check=False)
        out = tmp_path / f"{every}-{saved}"
        run_grid(grid, [cell], out, progress=False, run_cell=FakeTrain(crash={0}), retries=0)
        run_dir = out / cell.path
        if saved:
            (run_dir / "replay.pt").write_bytes(b"x")
        assert cell_state(run_dir, cell.config, resume=True) is expected, (every, saved)
        fake = FakeTrain()
        run_grid(grid, [cell], out, resume=True, progress=False, run_cell=fake)
        assert fake.calls == [(0, expected is CellState.RESUME)]
        kept = 2 if expected is CellState.RESUME else 1  # a restart wiped the interrupted run's metrics
        assert len((run_dir / "metrics.jsonl").read_text().splitlines()) == kept


def test_a_finished_run_with_another_config_is_set_aside_and_rerun(tmp_path: Path) -> None:
    grid = parse_grid(tiny_grid(seeds=1))
    run_grid(grid, expand(grid), tmp_path, progress=False, run_cell=FakeTrain())
    changed = parse_grid(tiny_grid(seeds=1, steps=300))
    cells = expand(changed)
    assert cell_state(tmp_path / cells[0].path, cells[0].config, resume=False) is CellState.STALE
    fake = FakeTrain()
    run_grid(changed, cells, tmp_path, progress=False, run_cell=fake)
    assert fake.calls == [(0, False)]
    assert (tmp_path / "cartpole/ppo-guided/seed-0.stale-1/summary.json").exists()


def test_a_cell_finished_elsewhere_while_the_grid_ran_is_skipped_not_wiped(tmp_path: Path) -> None:
    grid = parse_grid(tiny_grid(seeds=2))
    cells = expand(grid)
    other = FakeTrain()

    class FinishesSeedOneMeanwhile(FakeTrain):
        def __call__(self, config: RunConfig, run_dir: Path, resume: bool) -> dict[str, Any]:
            if config.seed == 0:  # another runner (or a copy from docs/results) finishes seed 1 meanwhile
                seed_one = tmp_path / cells[1].path
                seed_one.mkdir(parents=True)
                (seed_one / "config.yaml").write_text((run_dir / "config.yaml").read_text().replace(
                    "seed: 0", "seed: 1").replace(".s0", ".s1"))
                other(cells[1].config, seed_one, False)
            return super().__call__(config, run_dir, resume)

    fake = FinishesSeedOneMeanwhile()
    result = run_grid(grid, cells, tmp_path, progress=False, run_cell=fake)
    assert fake.calls == [(0, False)]
    assert [r.status for r in result.results] == ["finished", "skipped"]
    assert (tmp_path / cells[1].path / "summary.json").exists()


def test_a_narrowed_grid_run_into_the_same_directory_keeps_the_other_cells_listed(tmp_path: Path) -> None:
    grid = parse_grid(tiny_grid(seeds=2))
    run_grid(grid, expand(grid), tmp_path, progress=False, run_cell=FakeTrain())
    narrowed = parse_grid({**tiny_grid(seeds=2), "axes": {**tiny_grid()["axes"], "seeds": [1, 2]}})
    run_grid(narrowed, expand(narrowed), tmp_path, progress=False, run_cell=FakeTrain())
    listed = [c["path"] for c in json.loads((tmp_path / CELLS_FILE).read_text())["cells"]]
    assert sorted(listed) == [f"cartpole/ppo-guided/seed-{s}" for s in range(3)]
    other = parse_grid({**tiny_grid(seeds=1), "name": "another"})
    run_grid(other, expand(other), tmp_path, progress=False, run_cell=FakeTrain())
    assert [c["path"] for c in json.loads((tmp_path / CELLS_FILE).read_text())["cells"]] == [
        "cartpole/ppo-guided/seed-0"]  # another experiment's listing replaces it


def test_only_runs_the_matching_cells_and_lists_the_whole_grid(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from pogrl.cli.experiment import register

    app = typer.Typer()
    register(app)
    config = tmp_path / "grid.yaml"
    config.write_text(yaml.safe_dump(tiny_grid(seeds=3)))
    out = tmp_path / "out"
    runner = CliRunner()
    result = runner.invoke(app, ["experiment", str(config), "--out", str(out), "--dry-run", "--only", "*/seed-2",
                                 "--only", "cartpole/ppo-guided/seed-0"])
    assert result.exit_code == 0, result.output
    assert "2 cells" in result.output
    assert "seed-1" not in result.output
    result = runner.invoke(app, ["experiment", str(config), "--out", str(out), "--in-process", "--no-progress",
                                 "--only", "*/seed-1"])
    assert result.exit_code == 0, result.output
    assert "1 finished" in result.output
    assert [p.name for p in (out / "cartpole/ppo-guided").iterdir()] == ["seed-1"]  # nothing else ran
    listed = [c["path"] for c in json.loads((out / CELLS_FILE).read_text())["cells"]]
    assert listed == [f"cartpole/ppo-guided/seed-{s}" for s in range(3)]  # the report still expects all three
    result = runner.invoke(app, ["experiment", str(config), "--dry-run", "--only", "hopper/*"])
    assert result.exit_code == 2
    assert "--only 'hopper/*' matches no cell" in result.output


def test_select_keeps_grid_order() -> None:
    cells = expand(parse_grid(tiny_grid(seeds=3)), check=False)
    chosen = select(cells, ["*seed-2", "*seed-0"])
    assert [c.seed for c in chosen] == [0, 2]
    assert select(cells, []) == cells
    with pytest.raises(GridError, match="matches no cell"):
        select(cells, ["*seed-0", "pendulum/*"])


def test_in_process_with_parallel_is_refused(tmp_path: Path) -> None:
    grid = parse_grid(tiny_grid())
    with pytest.raises(ValueError, match="parallel 1"):
        run_grid(grid, expand(grid), tmp_path, parallel=2, in_process=True, progress=False)


def test_real_cells_in_process(tmp_path: Path) -> None:
    grid = parse_grid(tiny_grid(seeds=1))
    result = run_grid(grid, expand(grid), tmp_path, in_process=True, progress=False)
    assert [r.status for r in result.results] == ["finished"], result.failed
    summary = json.loads((tmp_path / "cartpole/ppo-guided/seed-0/summary.json").read_text())
    assert summary["global_samples"] >= 200
    assert summary["obs"] == "guided"
