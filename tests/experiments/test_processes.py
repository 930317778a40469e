"""The runner's default: every cell a `pogrl train` child; Ctrl-C leaves no process behind."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from pogrl.experiments import expand, parse_grid, run_grid
from tests.experiments.test_runner import TINY
from tests.integration.processes import alive, children_of, descendants_of, role_processes, wait_for


@pytest.mark.slow  # two real runs: ~25 s on an idle 2-core machine, over a minute under load
def test_cells_run_as_train_processes_two_at_a_time(tmp_path: Path) -> None:
    grid = parse_grid({"name": "procs", "base": TINY,
                       "axes": {"tasks": ["cartpole"], "algos": ["ppo"], "obs": ["partial"], "seeds": 2}})
    result = run_grid(grid, expand(grid), tmp_path, parallel=2, progress=False)
    assert [r.status for r in result.results] == ["finished", "finished"], [r.detail for r in result.failed]
    for seed in (0, 1):
        run_dir = tmp_path / f"cartpole/ppo-partial/seed-{seed}"
        summary = json.loads((run_dir / "summary.json").read_text())
        assert summary["global_samples"] >= 200
        assert (run_dir / "logs" / "router.log").exists()  # train_processes: its own router and services
        assert (run_dir / "train.log").exists()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_stops_every_child_and_their_services(tmp_path: Path, signum: signal.Signals) -> None:
    config = tmp_path / "grid.yaml"
    config.write_text(yaml.safe_dump({
        "name": "stop", "base": {**TINY, "steps": 10_000_000},
        "axes": {"tasks": ["cartpole"], "algos": ["ppo"], "obs": ["partial"], "seeds": 2},
    }))
    runner = subprocess.Popen([sys.executable, "-m", "pogrl.cli", "experiment", str(config), "--out",
                               str(tmp_path / "out"), "--parallel", "2", "--no-progress"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        # each `pogrl train` child has its router, scheduler, learner and one actor
        wait_for(lambda: len(children_of(runner.pid)) == 2
                 and all(len(role_processes(c)) == 4 for c in children_of(runner.pid)), 90, "two runs' services",
                 runner)
        every = descendants_of(runner.pid)
        print(f"live descendants before {signum.name}:", every)
        runner.send_signal(signum)
        assert runner.wait(timeout=60) == 130
        wait_for(lambda: alive(every) == [], 30, "every child and service to exit")
        print("observed: runner exit 130, no descendant left")
    finally:
        if runner.poll() is None:
            runner.kill()
            runner.wait()
