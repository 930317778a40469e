"""An algorithm registered from outside the package trains through `pogrl train`, as real processes."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import torch
import yaml

from tests.integration.processes import pogrl_command, processes_mentioning, train_command

ROOT = Path(__file__).resolve().parents[2]
STEPS = 1024


def test_a_plugin_algorithm_trains_through_pogrl_train_in_every_process(tmp_path: Path) -> None:
    config, run_dir = tmp_path / "toy.yaml", tmp_path / "run"
    config.write_text(yaml.safe_dump({"plugins": ["tests.plugins.toy_reinforce"], "algo": "toy-reinforce",
                                      "task": "cartpole", "obs": "partial", "mask": "1,3", "steps": STEPS,
                                      "actors": 1, "envs_per_actor": 2, "toy_reinforce": {"lr": 0.02}}))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    result = subprocess.run(train_command("--config", str(config), "--run-dir", str(run_dir)),
                            capture_output=True, timeout=300, check=False, env=env)
    assert result.returncode == 0, result.stderr.decode()[-3000:]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["algo"] == "toy-reinforce"
    assert summary["global_samples"] >= STEPS
    assert summary["iterations"] == summary["policy_version"] == STEPS // 128  # the plugin's preset batch
    resolved = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert resolved["presets"] == ["toy-reinforce/cartpole"]
    assert resolved["plugin_sections"]["toy_reinforce"] == {"batch_steps": 128, "lr": 0.02, "hidden": [16],
                                                            "gamma": 0.99, "gae_lambda": 1.0}
    records = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
    assert [r["toy/updates"] for r in records] == list(range(1, STEPS // 128 + 1))
    policy = torch.load(run_dir / "policy.pt", weights_only=True)
    assert policy  # the acting policy the actors ran, saved by the learner
    evaluation = subprocess.run(pogrl_command("eval", "--run-dir", str(run_dir), "--episodes", "3"),
                                capture_output=True, timeout=120, check=False, env=env)
    assert evaluation.returncode == 0, evaluation.stderr.decode()[-2000:]
    assert processes_mentioning(str(run_dir)) == []


def test_a_plugin_algorithm_must_be_named_by_its_module_and_meet_its_constraints(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    unknown = subprocess.run(train_command("--algo", "toy-reinforce", "--run-dir", str(tmp_path / "a")),
                             capture_output=True, timeout=60, check=False, env=env)
    assert unknown.returncode == 2
    assert "unknown algorithm 'toy-reinforce'" in unknown.stderr.decode()
    guided = subprocess.run(train_command("--set", "plugins=[tests.plugins.toy_reinforce]", "--algo", "toy-reinforce",
                                          "--obs", "guided", "--run-dir", str(tmp_path / "b")),
                            capture_output=True, timeout=60, check=False, env=env)
    assert guided.returncode == 2
    assert "toy-reinforce takes obs full or partial" in guided.stderr.decode()
    missing = subprocess.run(train_command("--set", "plugins=[no_such_module]", "--run-dir", str(tmp_path / "c")),
                             capture_output=True, timeout=60, check=False, env=env)
    assert missing.returncode == 2
    assert "plugins: cannot import 'no_such_module'" in missing.stderr.decode()
