"""A finished run's directory as `pogrl train` leaves it (config.yaml, metrics.jsonl, summary.json), written
from synthetic records: PPO's diagnostics, no KL (so its panel has no data)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from pogrl.services.config.settings import build_config, dump_config

BATCH = 256
ITERATIONS = 24
N_MIX = ITERATIONS * BATCH  # the last iteration's count: the N_MIX mark sits at the right edge


def record(i: int) -> dict[str, Any]:
    samples = i * BATCH
    p = min(1.0, samples / N_MIX)
    ret = 20.0 + 150.0 * (1 - math.exp(-i / 8))
    return {"iteration": i, "policy_version": i, "global_samples": samples, "return_last40": ret,
            "return_last40/full": ret * 1.05 if p < 0.9 else None,
            "return_last40/mixed": ret * 0.9 if 0.05 < p < 0.95 else None,
            "return_last40/partial": ret * 0.8 if p > 0.1 else None,
            "mix/p_partial": p, "time/wall_s": 0.5 * i, "time/update_s": 0.02, "dropped/policy_lag": i // 3,
            "loss/policy": -0.01 * i, "loss/value": 50.0 / i, "policy/entropy": 0.69 - 0.01 * i}


def summary() -> dict[str, Any]:
    last = record(ITERATIONS)
    return {"run_id": "done-run", "task": "cartpole", "algo": "ppo", "obs": "guided", "steps": N_MIX,
            "global_samples": N_MIX, "iterations": ITERATIONS, "policy_version": ITERATIONS, "episodes": 96,
            "episodes_incomplete": 2, "return_last40": last["return_last40"], "p_partial_final": 1.0,
            "dropped": {"policy_lag": 8}, "duplicates": 1, "wall_s": 12.5}


def write_run(run_dir: Path, iterations: int = ITERATIONS, finished: bool = True) -> Path:
    run_dir.mkdir(parents=True, exist_ok=True)
    dump_config(build_config({"run_id": "done-run", "task": "cartpole", "obs": "guided", "steps": N_MIX,
                              "n_mix": N_MIX}), run_dir / "config.yaml")
    lines = (json.dumps(record(i), sort_keys=True) + "\n" for i in range(1, iterations + 1))
    (run_dir / "metrics.jsonl").write_text("".join(lines))
    if finished:
        (run_dir / "summary.json").write_text(json.dumps(summary(), indent=2))
    return run_dir
