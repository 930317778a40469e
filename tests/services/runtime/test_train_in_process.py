"""The whole run on threads over the in-memory bus: every task id, every observation setting."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pogrl.services.config.settings import build_config
from pogrl.services.runtime.launcher import RunFailedError, train_in_process

TASKS = [
    "cartpole", "gym:Pendulum-v1", "rocksample-4-4", "rocksample-5-7", "rocksample-7-8", "lunarlander-pomdp",
    "noisy-lunarlander", "halfcheetah", "hopper", "inverted-double-pendulum", "reacher", "swimmer", "walker2d",
]
TINY_PPO = {"batch_steps": 64, "minibatches": 2, "epochs": 1}


@pytest.mark.parametrize("task", TASKS)
def test_every_task_trains_end_to_end(task: str, tmp_path: Path) -> None:
    config = build_config({"task": task, "steps": 200, "actors": 1, "envs_per_actor": 2, "chunk_rows": 16,
                           "ppo": TINY_PPO, "mixing_interval_s": 0.05})
    summary = train_in_process(config, tmp_path)
    assert summary["global_samples"] >= 200
    assert summary["iterations"] == summary["policy_version"] >= 3
    assert 0.0 <= summary["time_to_first_sample_s"] <= summary["time_to_first_update_s"] <= summary["wall_s"]
    assert (tmp_path / "policy.pt").exists()
    if task.startswith("rocksample"):
        assert "discounted_return_last40" in summary


@pytest.mark.parametrize(("obs", "first", "last"), [("full", 0.0, 0.0), ("partial", 1.0, 1.0), ("guided", 0.0, 1.0)])
def test_observation_settings_drive_the_acted_view(obs: str, first: float, last: float, tmp_path: Path) -> None:
    config = build_config({"task": "cartpole", "mask": "1,3", "obs": obs, "steps": 1024, "actors": 2,
                           "envs_per_actor": 2, "chunk_rows": 16, "ppo": {**TINY_PPO, "batch_steps": 128},
                           "mixing_interval_s": 0.05})
    summary = train_in_process(config, tmp_path)
    records = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    fractions = [r["mix/partial_fraction"] for r in records]
    assert summary["p_partial_final"] == last
    if obs == "guided":
        assert fractions[0] < 0.5 < fractions[-1]  # the share of partial samples grows over the run
        assert records[-1]["mix/p_partial"] == 1.0
    else:
        assert all(f == first for f in fractions)


def test_relabel_mode_acts_full_and_makes_each_batch_exactly_mixed(tmp_path: Path) -> None:
    config = build_config({"task": "cartpole", "mask": "1,3", "obs": "guided", "guided_mode": "relabel",
                           "steps": 1024, "actors": 1, "envs_per_actor": 2, "chunk_rows": 16,
                           "ppo": {**TINY_PPO, "batch_steps": 128}, "mixing_interval_s": 0.05})
    train_in_process(config, tmp_path)
    records = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    schedule = config.make_schedule()
    for record in records:
        n = record["batch_samples"]
        p = schedule.p_partial(record["global_samples"] - n)
        assert record["mix/partial_fraction"] == pytest.approx(round(n * p) / n)


ALGORITHM_CASES = [
    ("ppo", "cartpole", {"ppo": TINY_PPO}),
    ("ppo-lstm", "cartpole", {"ppo_lstm": {"batch_steps": 64, "epochs": 1, "lstm_hidden": 8}}),
    ("copos", "cartpole", {"copos": {"batch_steps": 64, "hidden": [8, 8], "vf_iters": 1}}),
    ("copos", "gym:Pendulum-v1", {"copos": {"batch_steps": 64, "hidden": [8, 8], "vf_iters": 1}}),
    ("trpo", "cartpole", {"trpo": {"batch_steps": 64, "hidden": [8, 8], "vf_iters": 1}}),
    ("sac", "gym:Pendulum-v1", {"sac": {"hidden": [16, 16], "batch_size": 16, "learning_starts": 64,
                                        "buffer_size": 2000, "iteration_updates": 32}}),
]


@pytest.mark.parametrize("obs", ["full", "partial", "guided"])
@pytest.mark.parametrize(("algo", "task", "settings"), ALGORITHM_CASES, ids=[f"{a}-{t}" for a, t, _ in ALGORITHM_CASES])
def test_every_algorithm_runs_with_every_observation_setting(
    algo: str, task: str, settings: dict[str, object], obs: str, tmp_path: Path
) -> None:
    config = build_config({"task": task, "algo": algo, "obs": obs, "steps": 256, "actors": 1, "envs_per_actor": 2,
                           "chunk_rows": 16, "mixing_interval_s": 0.05, **settings})
    summary = train_in_process(config, tmp_path)
    assert summary["algo"] == algo
    assert summary["global_samples"] >= 256
    assert summary["iterations"] == summary["policy_version"] >= 1
    assert summary["p_partial_final"] == {"full": 0.0, "partial": 1.0, "guided": 1.0}[obs]
    assert (tmp_path / "policy.pt").exists()


@pytest.mark.parametrize(("algo", "task", "settings"), ALGORITHM_CASES, ids=[f"{a}-{t}" for a, t, _ in ALGORITHM_CASES])
def test_every_actor_critic_runs_guided_with_an_asymmetric_critic(
    algo: str, task: str, settings: dict[str, object], tmp_path: Path
) -> None:
    section = algo.replace("-", "_")
    settings = {**settings, section: {**settings.get(section, {}), "critic_view": "full"}}  # type: ignore[dict-item]
    config = build_config({"task": task, "algo": algo, "obs": "guided", "steps": 256, "actors": 1,
                           "envs_per_actor": 2, "chunk_rows": 16, "mixing_interval_s": 0.05, **settings})
    assert getattr(config, section).critic_view == "full"
    summary = train_in_process(config, tmp_path)
    assert summary["global_samples"] >= 256
    assert summary["p_partial_final"] == 1.0


def test_sac_refuses_a_discrete_task(tmp_path: Path) -> None:
    config = build_config({"task": "cartpole", "algo": "sac", "steps": 64, "actors": 1})
    with pytest.raises(RunFailedError, match="continuous"):
        train_in_process(config, tmp_path)


def test_a_run_logs_each_iteration_to_jsonl_csv_and_tensorboard(tmp_path: Path) -> None:
    pytest.importorskip("tensorboard", reason="the tensorboard package is not installed")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    config = build_config({"task": "cartpole", "steps": 512, "actors": 1, "envs_per_actor": 2, "chunk_rows": 16,
                           "ppo": {**TINY_PPO, "batch_steps": 128}, "log": ["jsonl", "csv", "tensorboard"],
                           "mixing_interval_s": 0.05})
    train_in_process(config, tmp_path)
    records = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    rows = (tmp_path / "metrics.csv").read_text().splitlines()
    assert len(rows) == 1 + len(records) >= 1 + 4
    events = EventAccumulator(str(tmp_path / "tensorboard"))
    events.Reload()
    steps = [e.step for e in events.Scalars("global_samples")]
    assert steps == [r["global_samples"] for r in records]
