"""Every benchmark runs at tiny sizes and prints its ratio line: a broken benchmark fails here, not when
someone next measures with it. (The sizes say nothing of speed; the numbers are not checked.)"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
TINY: dict[str, list[str]] = {
    "bench_acting.py": ["--envs", "2", "--calls", "20", "--rounds", "1"],
    "bench_actor_overhead.py": ["--tasks", "cartpole", "--envs", "2", "--steps", "50", "--rounds", "1"],
    "bench_bus.py": ["--tasks", "rocksample-4-4", "--actors", "1", "--chunks", "50", "--broadcasts", "3"],
    "bench_chunk_build.py": ["--calls", "20", "--rounds", "1"],
    "bench_cli_startup.py": ["--repeat", "1"],
    "bench_copos_update.py": ["--rounds", "1"],
    "bench_end_to_end.py": ["--tasks", "cartpole", "--steps", "512", "--tiny"],
    "bench_learner_group.py": ["--updates", "1", "--batch", "128", "--sac-updates", "8"],
    "bench_mujoco_wrappers.py": ["--steps", "100", "--rounds", "1"],
    "bench_onpolicy_wallclock.py": ["--steps", "2000"],
    "bench_rocksample.py": ["--boards", "16", "--steps", "20", "--rounds", "1"],
    "bench_sample_efficiency.py": ["--tasks", "pendulum-sac,cartpole-ppo", "--seeds", "1", "--steps", "512",
                                   "--tiny"],
    "bench_sac_gpu.py": ["--updates", "5", "--rounds", "1", "--transitions", "2000"],
    "bench_sac_update.py": ["--updates", "5", "--rounds", "1", "--transitions", "2000"],
    "bench_startup.py": ["--steps", "256"],
    "bench_scaling.py": ["--actors", "1", "--seconds", "1", "--warmup", "0.5", "--rounds", "1"],
}


def test_every_benchmark_has_a_smoke_run() -> None:
    assert sorted(TINY) == sorted(p.name for p in BENCHMARKS.glob("bench_*.py"))


@pytest.mark.parametrize("script", sorted(TINY))
def test_the_benchmark_runs_at_tiny_sizes(script: str) -> None:
    if script == "bench_onpolicy_wallclock.py" and importlib.util.find_spec("sb3_contrib") is None:
        pytest.skip("its TRPO side needs sb3-contrib (the peers extra)")
    if script in ("bench_end_to_end.py", "bench_sample_efficiency.py") and importlib.util.find_spec(
            "stable_baselines3") is None:
        pytest.skip("its SB3 side needs stable-baselines3 (the peers extra)")
    result = subprocess.run([sys.executable, script, *TINY[script]], cwd=BENCHMARKS, capture_output=True,
                            text=True, timeout=240)
    assert result.returncode == 0, result.stderr[-3000:]
    said = result.stdout + result.stderr
    assert "ratio" in said or "no CUDA device" in said, said[-2000:]
