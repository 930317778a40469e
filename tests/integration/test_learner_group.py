"""`pogrl train` with a group of two learners (gloo on loopback) over the embedded Zenoh router: one rank is
SIGKILLed mid-run, the group restarts from rank 0's checkpoint, and the run spends its budget exactly."""

from __future__ import annotations

import json
import os
import signal
import subprocess
from pathlib import Path

import yaml

from pogrl.learner.checkpoint import load_checkpoint
from tests.integration.processes import (
    cmdline,
    interrupt,
    processes_mentioning,
    role_processes,
    train_command,
    wait_for,
)

STEPS, BATCH, CHUNK = 16384, 512, 32
CONFIG = {"task": "cartpole", "steps": STEPS, "actors": 2, "learners": 2, "envs_per_actor": 2, "chunk_rows": CHUNK,
          "ppo": {"batch_steps": BATCH, "minibatches": 2, "epochs": 1}, "checkpoint_every": 2}


def _iterations(run_dir: Path) -> int:
    path = run_dir / "metrics.jsonl"
    return path.read_text().count("\n") if path.exists() else 0


def _rank_1(launcher: subprocess.Popen[bytes]) -> int | None:
    for pid in role_processes(launcher.pid):
        words = cmdline(pid).split()
        if "learner" in words and "--rank" in words and words[words.index("--rank") + 1] == "1":
            return pid
    return None


def test_a_group_of_two_learners_restarts_together_and_spends_the_budget_exactly(tmp_path: Path) -> None:
    run_dir, config = tmp_path / "run", tmp_path / "run.yaml"
    config.write_text(yaml.safe_dump(CONFIG))
    launcher = subprocess.Popen(train_command("--config", str(config), "--run-dir", str(run_dir)),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        wait_for(lambda: _iterations(run_dir) >= 3, 180, "three group updates", launcher)
        rank_1 = _rank_1(launcher)
        assert rank_1 is not None
        os.kill(rank_1, signal.SIGKILL)
        print("SIGKILLed learner rank 1, pid", rank_1)
        _, stderr = launcher.communicate(timeout=240)
        assert launcher.returncode == 0, stderr.decode()[-3000:]
    finally:
        interrupt(launcher)
    summary = json.loads((run_dir / "summary.json").read_text())
    print("summary:", json.dumps(summary, sort_keys=True))
    assert summary["learners"] == 2
    assert summary["restarts"]["learner"] == 1
    assert summary["global_samples"] == STEPS  # the two ranks' counts, summed
    assert summary["iterations"] == summary["policy_version"] == STEPS // BATCH  # each update: both halves
    assert summary["duplicates"] == 0
    records = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
    assert [r["iteration"] for r in records] == list(range(1, STEPS // BATCH + 1))
    assert sum(r["batch_samples"] for r in records) == STEPS // 2  # rank 0 trains on its half of every batch
    ranks = load_checkpoint(run_dir / "checkpoint.pt")["group"]
    assert [r["counters"]["accepted_samples"] for r in ranks] == [STEPS // 2, STEPS // 2]
    assert set(ranks[0]["seen"]) == {"actor-0"}
    assert set(ranks[1]["seen"]) == {"actor-1"}
    assert (run_dir / "logs" / "learner-1.log").exists()
    assert processes_mentioning(str(run_dir)) == []
