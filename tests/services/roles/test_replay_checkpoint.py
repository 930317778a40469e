"""SAC's replay buffer checkpoint: optional, on its own cadence, restored by a resume."""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from pogrl.learner.checkpoint import CHECKPOINT_FILE, REPLAY_FILE, load_checkpoint, save_checkpoint
from pogrl.learner.off_policy import OffPolicyLearner
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import build_config
from pogrl.services.roles.learner_service import LearnerService
from pogrl.services.runtime.launcher import resume_config, train_in_process
from tests.learner.test_off_policy import chunks, make

SAC: dict[str, Any] = {
    "task": "gym:Pendulum-v1", "algo": "sac", "obs": "full", "actors": 1, "envs_per_actor": 2, "chunk_rows": 16,
    "sac": {"hidden": [16, 16], "batch_size": 16, "learning_starts": 64, "buffer_size": 4000, "iteration_updates": 64,
            "max_ahead_steps": 64},
    "mixing_interval_s": 0.05, "checkpoint_every": 2,
}


def test_replay_round_trips_through_its_checkpoint_file(tmp_path: Path) -> None:
    actor, learner = make(max_ahead=10_000)
    for chunk in chunks(actor, learner, 40):
        learner.ingest(chunk)
    path = tmp_path / REPLAY_FILE
    save_checkpoint(path, learner.replay.state_dict())
    _, fresh = make(max_ahead=10_000)
    fresh.replay.load_state_dict(load_checkpoint(path))
    assert len(fresh.replay) == len(learner.replay) == learner.counters.accepted_samples
    a = learner.replay.sample(64, np.random.default_rng(3), mode="insert")
    b = fresh.replay.sample(64, np.random.default_rng(3), mode="insert")
    for x, y in zip(a, b, strict=True):
        torch.testing.assert_close(x, y)


def test_a_resumed_sac_run_keeps_its_replay(tmp_path: Path) -> None:
    config = build_config({**SAC, "steps": 640, "sac": {**SAC["sac"], "replay_checkpoint_every": 4}})
    first = train_in_process(config, tmp_path)
    saved = load_checkpoint(tmp_path / REPLAY_FILE)
    state = load_checkpoint(tmp_path / CHECKPOINT_FILE)
    assert int(saved["added"]) == state["counters"]["accepted_samples"] == first["global_samples"]  # same moment

    resumed = LearnerService(MemoryBus(MemoryHub()), resume_config(tmp_path, steps=1280), tmp_path, resume=True)
    assert isinstance(resumed.core, OffPolicyLearner)
    assert len(resumed.core.replay) == first["global_samples"]  # the buffer came back whole

    second = train_in_process(resume_config(tmp_path, steps=1280), tmp_path, resume=True)
    records = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    after = [r for r in records if r["iteration"] > first["iterations"]]
    print(f"observed: {first['global_samples']} transitions saved; first resumed iteration holds "
          f"{after[0]['replay/transitions']} at {after[0]['global_samples']} samples")
    assert after[0]["replay/transitions"] == after[0]["global_samples"]  # old and new transitions, none lost
    assert second["global_samples"] >= 1280
    assert second["iterations"] > first["iterations"]


def test_replay_checkpoints_are_off_by_default(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    train_in_process(build_config({**SAC, "steps": 256}), tmp_path)
    assert (tmp_path / CHECKPOINT_FILE).exists()
    assert not (tmp_path / REPLAY_FILE).exists()
    with caplog.at_level(logging.WARNING, logger="pogrl"):
        resumed = LearnerService(MemoryBus(MemoryHub()), resume_config(tmp_path, steps=512), tmp_path, resume=True)
    assert isinstance(resumed.core, OffPolicyLearner)
    assert len(resumed.core.replay) == 0  # refills before updates continue
    assert any("empty replay" in r.getMessage() for r in caplog.records)  # and the log says so
