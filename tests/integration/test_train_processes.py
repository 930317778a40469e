"""`pogrl train` as real processes over a real Zenoh router on loopback."""

from __future__ import annotations

import json
import signal
import subprocess
from pathlib import Path

import pytest

from tests.integration.processes import (
    alive,
    descendants_of,
    processes_mentioning,
    role_processes,
    train_command,
    wait_for,
)

SUMMARY_FIELDS = {"task", "algo", "obs", "steps", "iterations", "policy_version", "wall_s", "return_last40"}


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    return tmp_path / "run"


@pytest.mark.slow  # a learning run (100k steps, 1.5-2 min on 2 cores); the other process tests check exact counts
def test_guided_ppo_learns_masked_cartpole_over_zenoh(run_dir: Path) -> None:
    result = subprocess.run(
        train_command("--task", "cartpole", "--algo", "ppo", "--obs", "guided", "--mask", "1,3",
                      "--steps", "100000", "--actors", "2", "--run-dir", str(run_dir)),
        capture_output=True, timeout=400, check=False,
    )
    assert result.returncode == 0, result.stderr.decode()[-3000:]
    summary = json.loads((run_dir / "summary.json").read_text())
    print("summary:", json.dumps(summary, sort_keys=True))
    assert set(summary) >= SUMMARY_FIELDS
    assert summary["global_samples"] >= 100_000
    assert summary["p_partial_final"] == 1.0
    assert summary["iterations"] == summary["policy_version"] >= 100_000 // 2048 - 2
    assert summary["return_last40"] >= 150
    lines = (run_dir / "metrics.jsonl").read_text().splitlines()
    assert len(lines) == summary["iterations"]
    p_partial = [json.loads(line)["mix/p_partial"] for line in lines]
    assert p_partial == sorted(p_partial)
    assert p_partial[-1] == 1.0
    assert (run_dir / "policy.pt").exists()
    assert (run_dir / "config.yaml").exists()
    assert processes_mentioning(str(run_dir)) == []


def start_long_run(run_dir: Path, actors: int) -> tuple[subprocess.Popen[bytes], list[int], list[int]]:
    """A run far from its end, once it has updated: the launcher, its roles and every process below it."""
    command = train_command("--steps", "10000000", "--actors", str(actors), "--run-dir", str(run_dir))
    launcher = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    metrics = run_dir / "metrics.jsonl"
    try:
        wait_for(lambda: metrics.exists() and metrics.read_text().count("\n") >= 1, 120, "a first update", launcher)
    except BaseException:
        launcher.kill()
        launcher.wait()
        raise
    return launcher, role_processes(launcher.pid), descendants_of(launcher.pid)


def test_ctrl_c_stops_every_process(run_dir: Path) -> None:
    launcher, roles, everything = start_long_run(run_dir, actors=2)
    try:
        print("injected SIGINT into the launcher; roles before:", roles, "all processes below it:", everything)
        assert len(roles) == 5  # router, scheduler, learner, 2 actors
        launcher.send_signal(signal.SIGINT)
        assert launcher.wait(timeout=60) == 130
        wait_for(lambda: alive(everything) == [], 30, "every process below the launcher to exit")
        print("observed: launcher exit 130, no process left (the warm interpreter's included)")
    finally:
        if launcher.poll() is None:
            launcher.kill()
            launcher.wait()


def test_a_killed_launcher_leaves_no_process_behind(run_dir: Path) -> None:
    """SIGKILL gives the launcher no chance to stop its roles: each must notice on its own (the spawned ones
    watch the launcher, the forked ones the warm interpreter, which exits with the launcher)."""
    launcher, roles, everything = start_long_run(run_dir, actors=1)
    try:
        assert len(roles) == 4  # router, scheduler, learner, 1 actor
        launcher.kill()
        launcher.wait(timeout=30)
        print("injected: SIGKILL to the launcher; processes below it before:", everything)
        wait_for(lambda: alive(everything) == [], 60, "every process below the killed launcher to exit")
        print("observed: no process left")
    finally:
        if launcher.poll() is None:
            launcher.kill()
            launcher.wait()
