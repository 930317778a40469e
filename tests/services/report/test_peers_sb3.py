"""benchmarks/peers_sb3.py: a few hundred steps of each peer, then `pogrl report` shows them as peers."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pogrl.services.report import load_experiment, rows

SCRIPT = Path(__file__).resolve().parents[3] / "benchmarks" / "peers_sb3.py"


@pytest.mark.slow
def test_peers_write_the_experiment_layout_and_report_reads_them(tmp_path: Path) -> None:
    for task, algos in (("rocksample-4-4", "ppo,trpo,ppo-lstm"), ("swimmer", "sac")):
        result = subprocess.run([sys.executable, str(SCRIPT), "--out", str(tmp_path), "--tasks", task, "--algos", algos,
                                 "--steps", "256", "--quick", "--log-every", "64"],
                                capture_output=True, text=True, timeout=240, check=False)
        assert result.returncode == 0, result.stderr[-3000:]
    summary = json.loads((tmp_path / "rocksample-4-4/sb3-ppo-partial/seed-0/summary.json").read_text())
    assert summary["peer"] == "sb3"
    assert summary["global_samples"] == 256
    assert summary["torch_threads"] == 1
    assert "discounted_return_last40" in summary
    table = {(r.group.task, r.group.method): r for r in rows(load_experiment(tmp_path))}
    assert set(table) == {("rocksample-4-4", "sb3-ppo-partial"), ("rocksample-4-4", "sb3-trpo-partial"),
                          ("rocksample-4-4", "sb3-ppo-lstm-partial"), ("swimmer", "sb3-sac-partial")}
    assert table[("rocksample-4-4", "sb3-trpo-partial")].paper == 8.57
    assert table[("rocksample-4-4", "sb3-ppo-lstm-partial")].label == "SB3 PPO-LSTM"
