"""A run resumed from its checkpoint continues its counters, its schedule and its metrics."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from pogrl.learner.checkpoint import CHECKPOINT_FILE, load_checkpoint, save_checkpoint
from pogrl.services.config.settings import build_config
from pogrl.services.runtime.launcher import RunFailedError, resume_config, train_in_process

BASE = {"task": "cartpole", "mask": "1,3", "obs": "guided", "n_mix": 2048, "actors": 1, "envs_per_actor": 2,
        "chunk_rows": 16, "ppo": {"batch_steps": 128, "minibatches": 2, "epochs": 1}, "mixing_interval_s": 0.05,
        "checkpoint_every": 2}


def records(run_dir: Path) -> list[dict[str, float]]:
    return [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]


def test_resume_continues_counters_schedule_and_metrics(tmp_path: Path) -> None:
    first = train_in_process(build_config({**BASE, "steps": 1024}), tmp_path)
    saved = load_checkpoint(tmp_path / CHECKPOINT_FILE)
    assert saved["counters"]["iteration"] == first["iterations"]
    second = train_in_process(resume_config(tmp_path, steps=2048), tmp_path, resume=True)
    assert second["global_samples"] >= 2048
    assert second["iterations"] > first["iterations"]
    assert second["policy_version"] == second["iterations"]
    lines = records(tmp_path)
    assert [r["iteration"] for r in lines] == list(range(1, second["iterations"] + 1))
    resumed = lines[first["iterations"]]
    assert resumed["global_samples"] > first["global_samples"]  # counted on, not from zero
    assert resumed["mix/p_partial"] >= first["p_partial_final"]  # the schedule continues where it was
    assert second["episodes"] > first["episodes"]


def test_metrics_written_after_the_checkpoint_are_replaced_on_resume(tmp_path: Path) -> None:
    train_in_process(build_config({**BASE, "steps": 1024}), tmp_path)
    state = load_checkpoint(tmp_path / CHECKPOINT_FILE)
    back = 4
    state["counters"]["iteration"] = back  # as if the learner died after iteration `back`
    state["counters"]["policy_version"] = back
    save_checkpoint(tmp_path / CHECKPOINT_FILE, state)
    summary = train_in_process(resume_config(tmp_path, steps=1536), tmp_path, resume=True)
    assert [r["iteration"] for r in records(tmp_path)] == list(range(1, summary["iterations"] + 1))


def test_resume_without_a_checkpoint_is_refused(tmp_path: Path) -> None:
    with pytest.raises(RunFailedError, match="checkpoint"):
        resume_config(tmp_path)


def test_a_checkpoint_of_another_format_is_refused(tmp_path: Path) -> None:
    path = tmp_path / CHECKPOINT_FILE
    save_checkpoint(path, {})
    state = load_checkpoint(path)
    state["format"] = 99
    torch.save(state, path)
    with pytest.raises(ValueError, match="format 99"):
        load_checkpoint(path)
