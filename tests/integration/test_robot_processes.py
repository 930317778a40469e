"""`pogrl train --actors 0` with `pogrl robot` attached: real processes over Zenoh on loopback, the
simulated robot (perturbed ball-in-cup) in a process of its own, the robot the run's only actor."""

from __future__ import annotations

import json
import signal
import subprocess
from pathlib import Path

import yaml

from pogrl.services.runtime.launcher import ENDPOINT_FILE
from tests.integration.processes import alive, children_of, pogrl_command, train_command, wait_for


def simulators(pid: int) -> list[int]:
    """Children of `pid` started by multiprocessing's spawn (the robot process; not its resource tracker)."""
    found = []
    for child in children_of(pid):
        try:
            cmdline = Path(f"/proc/{child}/cmdline").read_bytes()
        except OSError:
            continue
        if b"spawn_main" in cmdline:
            found.append(child)
    return found


def test_the_robot_actor_trains_a_launched_run(tmp_path: Path) -> None:
    config = tmp_path / "run.yaml"
    config.write_text(yaml.safe_dump({
        "run_id": "robot-proc", "task": "ball-in-cup", "algo": "copos", "obs": "guided", "steps": 400, "n_mix": 200,
        "actors": 0, "chunk_rows": 50, "task_options": {"max_steps": 50},
        "copos": {"batch_steps": 200, "hidden": [16, 16], "vf_iters": 1}}))
    robot_config = tmp_path / "robot.yaml"
    robot_config.write_text(yaml.safe_dump({"actor_id": "wam-0", "control_hz": 250.0,
                                            "task_options": {"string_length": 0.4, "action_delay": 1}}))
    run_dir = tmp_path / "run"
    launcher = subprocess.Popen(train_command("--config", str(config), "--run-dir", str(run_dir)),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    robot: subprocess.Popen[bytes] | None = None
    try:
        wait_for((run_dir / ENDPOINT_FILE).exists, 60, "the launcher's router endpoint", launcher)
        robot = subprocess.Popen(pogrl_command("robot", "--run-dir", str(run_dir), "--robot", str(robot_config)),
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        wait_for(lambda: simulators(robot.pid) != [], 60, "the simulated robot's own process", robot)
        simulator = simulators(robot.pid)
        _, err = launcher.communicate(timeout=240)
        assert launcher.returncode == 0, err.decode()[-3000:]
        robot_out, robot_err = robot.communicate(timeout=60)  # it leaves when the run is done
        assert robot.returncode == 0, robot_err.decode()[-3000:]
        timing = json.loads(robot_out.decode().strip().splitlines()[-1])
        summary = json.loads((run_dir / "summary.json").read_text())
        print("robot:", timing, "\nrun:", {k: summary[k] for k in ("global_samples", "iterations", "episodes")})
        assert summary["global_samples"] >= 400
        assert summary["iterations"] >= 2
        assert timing["actor_id"] == "wam-0"
        assert timing["env_steps"] >= 400
        assert timing["robot/periods"] == timing["env_steps"]
        assert summary["episodes"] == timing["robot/episodes"]  # every episode came from the robot
        wait_for(lambda: alive(simulator) == [], 30, "the simulated robot process to exit")
    finally:
        for proc in (robot, launcher):
            if proc is not None and proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
                proc.wait(timeout=30)
