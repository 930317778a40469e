"""SAC's recorded policy lag under the default cadence (`sac.iteration_updates`, `sac.max_ahead_steps`)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pogrl.learner.sac import SACConfig
from pogrl.services.config.settings import build_config
from pogrl.services.runtime.launcher import train_in_process

BUFFER = 256


@pytest.mark.slow  # some 4000 real updates on threads; tests/learner/test_staleness.py pins the same bound fast
def test_sac_lag_in_updates_is_bounded_by_the_replay_and_the_cadence(tmp_path: Path) -> None:
    defaults = SACConfig()
    config = build_config({"task": "gym:Pendulum-v1", "algo": "sac", "steps": 4000, "actors": 1,
                           "envs_per_actor": 2, "chunk_rows": 16, "mixing_interval_s": 0.05,
                           "sac": {"hidden": [16, 16], "batch_size": 16, "learning_starts": 64,
                                   "buffer_size": BUFFER}})
    assert (config.sac.iteration_updates, config.sac.max_ahead_steps) == (defaults.iteration_updates,
                                                                          defaults.max_ahead_steps)
    train_in_process(config, tmp_path)
    records = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    assert records[-1]["updates"] > 3 * defaults.iteration_updates
    # a sample still in the replay was stepped at most BUFFER + max_ahead_steps updates' worth of data ago,
    # by a policy at most one iteration older than the newest (plus one more in delivery)
    bound = defaults.updates_per_step * (BUFFER + defaults.max_ahead_steps) + 2 * defaults.iteration_updates
    assert records[-1]["updates"] > bound  # lag counted from version 0 would exceed it
    for record in records:
        assert 0 <= record["lag/updates_mean"] <= record["lag/updates_max"] <= bound
        assert 0 <= record["lag/versions_mean"] <= record["lag/versions_max"] <= record["policy_version"]
    assert records[-1]["lag/versions_max"] >= 1  # later iterations train on samples of earlier versions
