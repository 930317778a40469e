"""`pogrl train` restarts a crashed scheduler from its state file (`--resume`); an off-policy run, paced by
the scheduler's credits, completes with its counts exact and its ahead bound kept (real processes)."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import yaml

from pogrl.scheduler.persistence import SCHEDULER_STATE_FILE, load_state
from tests.integration.processes import alive, descendants_of, interrupt, train_command, wait_for
from tests.integration.test_actor_crash import cmdline

STEPS, STARTS, MAX_AHEAD, ENVS = 2000, 200, 100, 2


def scheduler_pid(launcher: subprocess.Popen[bytes]) -> int | None:
    for pid in descendants_of(launcher.pid):
        if "scheduler" in cmdline(pid).split():
            return pid
    return None


def test_sigkill_the_scheduler_mid_run_it_is_restarted_and_counts_stay_exact(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    config = tmp_path / "run.yaml"
    config.write_text(yaml.safe_dump({
        "task": "gym:Pendulum-v1", "algo": "sac", "obs": "full", "steps": STEPS, "actors": 2, "envs_per_actor": ENVS,
        "chunk_rows": 16, "mixing_interval_s": 0.2,
        "sac": {"hidden": [16, 16], "batch_size": 32, "learning_starts": STARTS, "iteration_updates": 200,
                "max_ahead_steps": MAX_AHEAD},
    }))
    launcher = subprocess.Popen(train_command("--config", str(config), "--run-dir", str(run_dir)),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    metrics = run_dir / "metrics.jsonl"
    try:
        wait_for(lambda: metrics.exists() and metrics.read_text().count("\n") >= 2, 180, "two iterations", launcher)
        victim = scheduler_pid(launcher)
        assert victim is not None
        launcher_children = descendants_of(launcher.pid)
        before = load_state(run_dir / SCHEDULER_STATE_FILE)
        assert before is not None
        subprocess.run(["kill", "-KILL", str(victim)], check=True)
        print(f"injected: SIGKILL to the scheduler (pid {victim}) at {before['global_samples']} samples, "
              f"grants {[line[0] for line in before['credits']['accounts'].values()]}")
        wait_for(lambda: scheduler_pid(launcher) not in (None, victim), 60, "a replacement scheduler", launcher)
        replacement = scheduler_pid(launcher)
        assert replacement is not None
        assert "--resume" in cmdline(replacement).split()
        assert launcher.wait(timeout=300) == 0, launcher.stderr.read().decode()[-2000:]  # type: ignore[union-attr]
    finally:
        interrupt(launcher)
    summary = json.loads((run_dir / "summary.json").read_text())
    records = [json.loads(line) for line in metrics.read_text().splitlines()]
    after = load_state(run_dir / SCHEDULER_STATE_FILE)
    assert after is not None
    ahead = [r["global_samples"] - STARTS - r["updates"] for r in records]
    print(f"observed: replacement pid {replacement}; run done at {summary['global_samples']} samples, "
          f"{records[-1]['updates']} updates, duplicates {summary['duplicates']}; ahead at each iteration {ahead}; "
          f"the new scheduler's file: {after['global_samples']} samples")
    assert summary["global_samples"] == STEPS  # credits: exactly the budget, across the restart
    assert records[-1]["updates"] == math.floor(summary["global_samples"] - STARTS)
    assert summary["duplicates"] == 0
    assert all(0 <= a <= MAX_AHEAD + ENVS - 1 for a in ahead)
    assert after["global_samples"] == STEPS
    assert sum(line[1] for line in after["credits"]["accounts"].values()) == STEPS  # per-actor counts add up
    wait_for(lambda: alive(launcher_children) == [], 30, "every child to exit")
