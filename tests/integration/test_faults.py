"""Faults injected into real processes over real Zenoh: each test prints what it did and saw."""

from __future__ import annotations

import json
import signal
import subprocess
from pathlib import Path

import yaml

from pogrl.learner.checkpoint import CHECKPOINT_FILE, load_checkpoint
from tests.integration.processes import alive, descendants_of, processes_mentioning, train_command, wait_for
from tests.integration.test_actor_crash import cmdline


def metric_lines(run_dir: Path) -> list[dict[str, float]]:
    path = run_dir / "metrics.jsonl"
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


def learner_pid(launcher: subprocess.Popen[bytes]) -> int | None:
    for pid in descendants_of(launcher.pid):
        if " learner " in cmdline(pid):
            return pid
    return None


def test_sigkill_learner_it_is_resumed_ctrl_c_keeps_its_count_and_resume_continues_it(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    config = tmp_path / "run.yaml"
    config.write_text(yaml.safe_dump({
        "task": "cartpole", "mask": "1,3", "obs": "guided", "steps": 1_000_000, "n_mix": 20_000, "actors": 1,
        "envs_per_actor": 4, "ppo": {"batch_steps": 512, "minibatches": 4, "epochs": 2}, "checkpoint_every": 2,
    }))
    launcher = subprocess.Popen(train_command("--config", str(config), "--run-dir", str(run_dir)),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        wait_for(lambda: len(metric_lines(run_dir)) >= 5, 120, "five learner iterations", launcher)
        victim = learner_pid(launcher)
        subprocess.run(["kill", "-KILL", str(victim)], check=True)
        killed_at = len(metric_lines(run_dir))
        print(f"injected: SIGKILL to the learner (pid {victim}) after {killed_at} iterations")
        wait_for(lambda: learner_pid(launcher) not in (None, victim), 60, "a restarted learner", launcher)
        assert "--resume-if-present" in cmdline(learner_pid(launcher) or 0)  # from its checkpoint
        wait_for(lambda: len(metric_lines(run_dir)) > killed_at, 120, "an iteration of the restarted learner",
                 launcher)
        children = descendants_of(launcher.pid)
        launcher.send_signal(signal.SIGINT)
        print("injected: SIGINT to the launcher")
        assert launcher.wait(timeout=60) == 130
        wait_for(lambda: alive(children) == [], 30, "every child to exit")
    finally:
        if launcher.poll() is None:
            launcher.kill()
            launcher.wait()
    before = metric_lines(run_dir)
    checkpointed = list(before)  # what the stopped learner wrote
    assert load_checkpoint(run_dir / CHECKPOINT_FILE)["counters"]["iteration"] == before[-1]["iteration"]  # on SIGTERM
    target = before[-1]["global_samples"] + 2_000
    result = subprocess.run(train_command("--resume", str(run_dir), "--steps", str(target)),
                            capture_output=True, timeout=300, check=False)
    assert result.returncode == 0, result.stderr.decode()[-2000:]
    summary = json.loads((run_dir / "summary.json").read_text())
    after = metric_lines(run_dir)
    print(f"observed: resumed to iteration {summary['iterations']}, {summary['global_samples']} samples "
          f"(interrupted at iteration {checkpointed[-1]['iteration']}, {checkpointed[-1]['global_samples']} samples)")
    assert [r["iteration"] for r in after] == list(range(1, summary["iterations"] + 1))
    assert summary["iterations"] > checkpointed[-1]["iteration"] - 2  # at most the un-checkpointed tail redone
    assert summary["global_samples"] >= target
    assert summary["policy_version"] == summary["iterations"]
    samples = [r["global_samples"] for r in after]
    assert samples == sorted(set(samples))  # the count went on from the checkpoint, never back or twice


def test_sigint_during_startup_still_cleans_up(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    launcher = subprocess.Popen(train_command("--steps", "1000000", "--run-dir", str(run_dir)),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        wait_for(lambda: len(descendants_of(launcher.pid)) >= 3, 60, "services to start", launcher)
        children = descendants_of(launcher.pid)
        launcher.send_signal(signal.SIGINT)
        print(f"injected: SIGINT to the launcher while {len(children)} children start")
        assert launcher.wait(timeout=60) == 130
        wait_for(lambda: alive(children) == [], 30, "every child to exit")
        # a child started after the snapshot names the run directory in its command line
        wait_for(lambda: processes_mentioning(str(run_dir)) == [], 60, "late-started children to exit")
        print("observed: exit 130, no child left")
    finally:
        if launcher.poll() is None:
            launcher.kill()
            launcher.wait()
