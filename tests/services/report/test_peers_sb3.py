"""benchmarks/peers_sb3.py: a few hundred steps of each peer, then `pogrl report` shows them as peers."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from pogrl.services.report import load_experiment, rows

SCRIPT = Path(__file__).resolve().parents[3] / "benchmarks" / "peers_sb3.py"


def _peers() -> ModuleType:
    if "peers_sb3" not in sys.modules:  # dataclasses look their module up there
        spec = importlib.util.spec_from_file_location("peers_sb3", SCRIPT)
        assert spec is not None
        assert spec.loader is not None
        sys.modules["peers_sb3"] = module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    return sys.modules["peers_sb3"]


class _Corridor(gym.Env[np.ndarray, np.int64]):
    """Reward 1 per step; an episode ends after `length` steps."""

    observation_space = gym.spaces.Box(0.0, 1.0, (1,))
    action_space = gym.spaces.Discrete(2)

    def __init__(self, length: int) -> None:
        self.length, self.t = length, 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        self.t = 0
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action: np.int64) -> tuple[np.ndarray, float, bool, bool, dict]:
        self.t += 1
        return np.zeros(1, dtype=np.float32), 1.0, self.t == self.length, False, {}


def test_environments_of_one_vector_share_one_tally() -> None:
    peers = _peers()
    tally = peers.EpisodeTally(discount=0.5)
    short, long = peers.EpisodeLog(_Corridor(2), tally), peers.EpisodeLog(_Corridor(3), tally)
    for env in (short, long):
        env.reset()
    for _ in range(3):
        for env in (short, long):
            _, _, terminated, _, _ = env.step(0)
            if terminated:
                env.reset()
    record = tally.record()
    assert record["global_samples"] == 6
    assert record["episodes"] == 2  # the short corridor once, the long one once; the second short one is open
    assert record["return_last40"] == pytest.approx((2 + 3) / 2)
    assert record["discounted_return_last40"] == pytest.approx(((1 + 0.5) + (1 + 0.5 + 0.25)) / 2)


@pytest.mark.parametrize(("args", "message"), [
    (["--envs", "0"], "--envs must be at least 1"),
    (["--envs", "3", "--algos", "ppo"], "2048 samples per update"),
    (["--envs", "3", "--algos", "trpo"], "2000 samples per update"),
    (["--algos", "ppo,dqn"], "unknown algo 'dqn'"),
    (["--tasks", "hopper,pong"], "unknown task 'pong'"),
    (["--views", "guided"], "unknown view 'guided'"),
])
def test_bad_arguments_are_named_before_anything_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                       args: list[str], message: str) -> None:
    with pytest.raises(SystemExit) as exit_info:
        _peers().main(["--out", str(tmp_path / "out"), "--tasks", "hopper", *args])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_peers_write_the_experiment_layout_and_report_reads_them(tmp_path: Path) -> None:
    for task, algos, envs in (("rocksample-4-4", "ppo,trpo,ppo-lstm", "1"), ("swimmer", "sac", "1"),
                              ("hopper", "ppo,sac", "4")):
        result = subprocess.run([sys.executable, str(SCRIPT), "--out", str(tmp_path), "--tasks", task, "--algos", algos,
                                 "--steps", "256", "--quick", "--log-every", "64", "--envs", envs],
                                capture_output=True, text=True, timeout=240, check=False)
        assert result.returncode == 0, result.stderr[-3000:]
    summary = json.loads((tmp_path / "rocksample-4-4/sb3-ppo-partial/seed-0/summary.json").read_text())
    assert summary["peer"] == "sb3"
    assert summary["global_samples"] == 256
    assert summary["torch_threads"] == 1
    assert "discounted_return_last40" in summary
    for algo in ("ppo", "sac"):  # four environments: the same budget, a metrics line at each multiple of 64
        vector = json.loads((tmp_path / f"hopper/sb3-{algo}-partial/seed-0/summary.json").read_text())
        assert (vector["envs"], vector["global_samples"]) == (4, 256)
        lines = (tmp_path / f"hopper/sb3-{algo}-partial/seed-0/metrics.jsonl").read_text().splitlines()
        assert [json.loads(line)["global_samples"] for line in lines] == [64, 128, 192, 256]
    table = {(r.group.task, r.group.method): r for r in rows(load_experiment(tmp_path))}
    assert set(table) == {("rocksample-4-4", "sb3-ppo-partial"), ("rocksample-4-4", "sb3-trpo-partial"),
                          ("rocksample-4-4", "sb3-ppo-lstm-partial"), ("swimmer", "sb3-sac-partial"),
                          ("hopper", "sb3-ppo-partial"), ("hopper", "sb3-sac-partial")}
    assert table[("rocksample-4-4", "sb3-trpo-partial")].paper == 8.57
    assert table[("rocksample-4-4", "sb3-ppo-lstm-partial")].label == "SB3 PPO-LSTM"
