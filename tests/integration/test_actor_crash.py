"""A crashed actor is replaced; the run completes and its counts stay exact."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import yaml

from tests.integration.processes import alive, descendants_of, interrupt, train_command, wait_for


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def actor_pids(launcher: subprocess.Popen[bytes]) -> dict[str, int]:
    found = {}
    for pid in descendants_of(launcher.pid):
        words = cmdline(pid).split()
        if "actor" in words:
            found[words[words.index("--index") + 1]] = pid
    return found


def test_sigkill_an_actor_mid_run_it_is_replaced_and_counts_stay_exact(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    config = tmp_path / "run.yaml"
    config.write_text(yaml.safe_dump({
        "task": "cartpole", "steps": 12_000, "actors": 2, "envs_per_actor": 2,
        "ppo": {"batch_steps": 1024, "minibatches": 8, "epochs": 2},
    }))
    launcher = subprocess.Popen(train_command("--config", str(config), "--run-dir", str(run_dir)),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    metrics = run_dir / "metrics.jsonl"
    try:
        wait_for(lambda: metrics.exists() and metrics.read_text().count("\n") >= 2, 120, "two iterations", launcher)
        victim = actor_pids(launcher)["1"]
        launcher_children = descendants_of(launcher.pid)
        subprocess.run(["kill", "-KILL", str(victim)], check=True)
        print(f"injected: SIGKILL to actor-1 (pid {victim})")
        wait_for(lambda: actor_pids(launcher).get("1") not in (None, victim), 60, "a replacement actor-1", launcher)
        replacement = actor_pids(launcher)["1"]
        assert "--restart 1" in cmdline(replacement)
        assert launcher.wait(timeout=300) == 0, launcher.stderr.read().decode()[-2000:]  # type: ignore[union-attr]
    finally:
        interrupt(launcher)
    summary = json.loads((run_dir / "summary.json").read_text())
    lines = [json.loads(line) for line in metrics.read_text().splitlines()]
    print(f"observed: replacement pid {replacement}, run done at {summary['global_samples']} samples, "
          f"duplicates {summary['duplicates']}, dropped {summary['dropped']}")
    assert summary["global_samples"] >= 12_000
    assert summary["duplicates"] == 0  # the new incarnation's chunk ids never collide with the old one's
    assert sum(line["batch_samples"] for line in lines) == summary["global_samples"]  # every accepted sample trained
    wait_for(lambda: alive(launcher_children) == [], 30, "every child to exit")
