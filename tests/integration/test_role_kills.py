"""Each role of a local run SIGKILLed mid-run (real processes, real Zenoh on loopback): the launcher restarts
it, the run completes with exact counts; a `stop` command ends a run cleanly and `--resume` finishes it."""

from __future__ import annotations

import json
import subprocess
import urllib.request
from pathlib import Path
from typing import Any

import pytest
import yaml

from pogrl.learner.checkpoint import load_checkpoint
from pogrl.proto import PROTOCOL_MAJOR, Command, Keys, encode
from pogrl.proto.messages import CommandName
from pogrl.services.bus.security import CONTROL_USER
from pogrl.services.bus.zenoh_bus import ZenohBus
from pogrl.services.config.settings import BusSettings, load_config
from tests.integration.processes import alive, descendants_of, interrupt, pogrl_command, train_command, wait_for
from tests.integration.test_actor_crash import cmdline

STEPS, CHUNK, BATCH = 4096, 32, 512
CONFIG = {"task": "cartpole", "steps": STEPS, "actors": 1, "envs_per_actor": 2, "chunk_rows": CHUNK,
          "ppo": {"batch_steps": BATCH, "minibatches": 2, "epochs": 1}, "checkpoint_every": 2}
KILLED_AT = 3  # iterations done when the role is killed: the learner's checkpoint is one iteration older
ROLE_KEYS = {"actor": "actors", "learner": "learner", "scheduler": "scheduler", "router": "router", "api": "api"}


def role_pid(launcher: subprocess.Popen[bytes], role: str) -> int | None:
    for pid in descendants_of(launcher.pid):
        words = cmdline(pid).split()
        if "pogrl.cli.main" in words and words[words.index("pogrl.cli.main") + 1] == role:
            return pid
    return None


def metrics(run_dir: Path) -> list[dict[str, Any]]:
    path = run_dir / "metrics.jsonl"
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


def start(tmp_path: Path, api_port: int | None = None) -> tuple[subprocess.Popen[bytes], Path]:
    run_dir, config = tmp_path / "run", tmp_path / "run.yaml"
    config.write_text(yaml.safe_dump(CONFIG))
    args = ["--config", str(config), "--run-dir", str(run_dir)]
    command = (pogrl_command("train", *args, "--no-progress", "--api-port", str(api_port)) if api_port
               else train_command(*args))
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE), run_dir


def assert_exact(run_dir: Path, summary: dict[str, Any]) -> None:
    """The budget within one chunk's rows, every accepted sample trained once, the metrics contiguous."""
    lines = metrics(run_dir)
    assert summary["steps"] <= summary["global_samples"] < summary["steps"] + CHUNK
    assert [r["iteration"] for r in lines] == list(range(1, summary["iterations"] + 1))
    assert sum(r["batch_samples"] for r in lines) == summary["global_samples"]  # a duplicate is never a sample
    assert summary["policy_version"] == summary["iterations"]


@pytest.mark.parametrize("role", list(ROLE_KEYS))
def test_sigkill_a_role_mid_run_it_is_restarted_and_the_run_completes_exactly(
        role: str, tmp_path: Path, free_port: Any) -> None:
    api_port = free_port() if role == "api" else None
    launcher, run_dir = start(tmp_path, api_port)
    try:
        wait_for(lambda: len(metrics(run_dir)) >= KILLED_AT, 120, f"{KILLED_AT} iterations", launcher)
        if role == "api":  # the run needs no API: paused, it cannot finish before a new one answers
            send_command(run_dir, "pause")
            wait_for(lambda: api_status(api_port) is not None, 120, "the API", launcher)
        victim = role_pid(launcher, role)
        assert victim is not None
        children = descendants_of(launcher.pid)
        subprocess.run(["kill", "-KILL", str(victim)], check=True)
        print(f"injected: SIGKILL to the {role} (pid {victim}) after {len(metrics(run_dir))} iterations")
        if role == "api":
            wait_for(lambda: role_pid(launcher, "api") not in (None, victim) and api_status(api_port) is not None,
                     120, "a restarted API that answers", launcher)
            control(run_dir, "resume")  # through the restarted API, with the run's token
        rc = launcher.wait(timeout=180)
        stderr = launcher.stderr.read().decode()  # type: ignore[union-attr]
        assert rc == 0, stderr[-3000:]
    finally:
        interrupt(launcher)
    summary = json.loads((run_dir / "summary.json").read_text())
    print(f"observed: {summary['global_samples']} samples in {summary['iterations']} iterations, restarts "
          f"{summary['restarts']}, duplicates {summary['duplicates']}, dropped {summary['dropped']}")
    assert_exact(run_dir, summary)
    assert summary["restarts"][ROLE_KEYS[role]] >= 1
    if role == "learner":
        assert "resumed at iteration" in (run_dir / "logs" / "learner.log").read_text()  # not from zero
    wait_for(lambda: alive(children) == [], 30, "every child to exit")


def send_command(run_dir: Path, name: CommandName) -> None:
    """A Command on the run's bus as the operator's user (the one the launcher watches with)."""
    config = load_config(run_dir / "config.yaml")
    endpoint = (run_dir / "router_endpoint").read_text().strip()
    bus = ZenohBus(BusSettings(mode="client", connect=[endpoint], security=config.bus.security.as_user(CONTROL_USER)))
    try:
        command = Command(v=PROTOCOL_MAJOR, run_id=config.run_id, command=name, issued_by="test")
        bus.publish(Keys(config.run_id).command, encode(command), reliable=True)
    finally:
        bus.close()


def control(run_dir: Path, command: str) -> None:
    """`pogrl control COMMAND --run-dir RUN_DIR`: a Command through the run's API (its address and token)."""
    result = subprocess.run(pogrl_command("control", command, "--run-dir", str(run_dir)), capture_output=True,
                            timeout=60, check=False)
    assert result.returncode == 0, result.stderr.decode()[-2000:]


def api_status(port: int | None) -> dict[str, Any] | None:
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/v1/status", timeout=5) as response:
            return dict(json.loads(response.read()))
    except OSError:
        return None


def test_a_stop_command_ends_the_run_cleanly_and_resume_finishes_the_budget(tmp_path: Path) -> None:
    launcher, run_dir = start(tmp_path)
    try:
        wait_for(lambda: len(metrics(run_dir)) >= KILLED_AT, 120, f"{KILLED_AT} iterations", launcher)
        children = descendants_of(launcher.pid)
        send_command(run_dir, "stop")
        print(f"injected: a stop command after {len(metrics(run_dir))} iterations")
        rc = launcher.wait(timeout=120)
        stdout = launcher.stdout.read().decode()  # type: ignore[union-attr]
        stderr = launcher.stderr.read().decode()  # type: ignore[union-attr]
    finally:
        interrupt(launcher)
    assert rc == 0, stderr[-3000:]
    assert "restart" not in stderr  # every role stopped on purpose: nothing to restart
    assert f"pogrl train --resume {run_dir}" in stderr
    assert "result: " in stdout
    stopped = json.loads((run_dir / "summary.json").read_text())
    assert stopped["stopped"] is True
    assert 0 < stopped["global_samples"] < STEPS
    assert load_checkpoint(run_dir / "checkpoint.pt")["counters"]["accepted_samples"] == stopped["global_samples"]
    wait_for(lambda: alive(children) == [], 30, "every child to exit")
    resumed = subprocess.run(train_command("--resume", str(run_dir)), capture_output=True, timeout=300, check=False)
    assert resumed.returncode == 0, resumed.stderr.decode()[-3000:]
    summary = json.loads((run_dir / "summary.json").read_text())
    print(f"observed: stopped at {stopped['global_samples']} samples, iteration {stopped['iterations']}; resumed "
          f"to {summary['global_samples']} in {summary['iterations']} iterations")
    assert "stopped" not in summary
    assert summary["iterations"] > stopped["iterations"]
    assert_exact(run_dir, summary)
