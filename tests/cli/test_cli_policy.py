"""`pogrl eval` and `pogrl export` on tiny runs trained in this process."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import msgspec
import numpy as np
import pytest
from typer.testing import CliRunner

from pogrl.actor.evaluation import EvalSettings, evaluate
from pogrl.actor.robot.task_driver import TaskDriver
from pogrl.cli.main import app
from pogrl.policy.greedy import GreedyPolicy
from pogrl.policy.saved import load_policy
from pogrl.services.config.settings import build_config
from pogrl.services.runtime.launcher import train_in_process

TINY = {"steps": 256, "actors": 1, "envs_per_actor": 2, "chunk_rows": 16, "mixing_interval_s": 0.05}


@pytest.fixture(scope="module")
def cartpole_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    run_dir = tmp_path_factory.mktemp("cartpole")
    config = build_config({"task": "cartpole", "mask": "1,3", "algo": "ppo", "obs": "guided", **TINY,
                           "ppo": {"batch_steps": 64, "minibatches": 2, "epochs": 1}})
    train_in_process(config, run_dir)
    return run_dir


def eval_json(*args: str) -> dict[str, object]:
    result = CliRunner().invoke(app, ["eval", *args])
    assert result.exit_code == 0, result.output
    report: dict[str, object] = json.loads(result.output)
    return report


def test_eval_prints_mean_stderr_and_no_success_for_cartpole(cartpole_run: Path) -> None:
    report = eval_json("--run-dir", str(cartpole_run), "--episodes", "5", "--obs", "partial", "--returns")
    assert report["episodes"] == 5
    assert report["view"] == "partial"
    assert report["stochastic"] is False
    returns = report["returns"]
    assert isinstance(returns, list)
    assert len(returns) == 5
    assert all(r >= 1 for r in returns)
    assert report["mean"] == pytest.approx(np.mean(returns))
    assert report["stderr"] == pytest.approx(np.std(returns, ddof=1) / np.sqrt(5))
    assert report["success_rate"] is None
    assert report["discounted_mean"] is None


def test_deterministic_eval_is_repeatable_and_matches_the_library(cartpole_run: Path) -> None:
    args = ("--run-dir", str(cartpole_run), "--episodes", "3", "--returns")
    first, second = eval_json(*args), eval_json(*args)
    assert first["returns"] == second["returns"]
    saved = load_policy(cartpole_run)
    from pogrl.services.config.settings import load_config

    task = load_config(cartpole_run / "config.yaml").make_task()
    direct = evaluate(TaskDriver(task), GreedyPolicy(saved), saved.layout, EvalSettings(episodes=3, seed=10_000))
    assert direct.returns == first["returns"]


def test_stochastic_and_full_view_eval_run(cartpole_run: Path) -> None:
    report = eval_json("--run-dir", str(cartpole_run), "--episodes", "3", "--obs", "full", "--stochastic")
    assert report["view"] == "full"
    assert report["stochastic"] is True
    assert report["episodes"] == 3


def test_eval_reports_the_discounted_mean_where_the_task_has_a_discount(tmp_path: Path) -> None:
    config = build_config({"task": "rocksample-4-4", "algo": "ppo", "obs": "partial", **TINY,
                           "ppo": {"batch_steps": 64, "minibatches": 2, "epochs": 1}})
    train_in_process(config, tmp_path)
    report = eval_json("--run-dir", str(tmp_path), "--episodes", "4", "--stochastic")
    assert isinstance(report["discounted_mean"], float)
    assert report["success_rate"] is None


def test_eval_of_a_directory_without_a_run_fails_cleanly(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["eval", "--run-dir", str(tmp_path)])
    assert result.exit_code == 2


def test_a_recurrent_policy_with_an_asymmetric_critic_evaluates_on_the_partial_view_alone(tmp_path: Path) -> None:
    """At test time only the policy's LSTM runs: its actions do not depend on the critic (which read
    full-view frames in training), so they equal those of the same weights with a plain critic."""
    config = build_config({"task": "gym:Pendulum-v1", "algo": "ppo-lstm", "obs": "partial", "history_length": 1,
                           **TINY, "ppo_lstm": {"batch_steps": 64, "epochs": 1, "lstm_hidden": 8,
                                                "critic_view": "full", "obs_norm": True}})
    train_in_process(config, tmp_path)
    saved = load_policy(tmp_path)
    assert saved.spec.critic_full
    assert saved.spec.obs_norm
    assert float(saved.state_dict["obs_std"].max()) > 1.5  # the statistics moved and are applied
    for stochastic in (False, True):
        report = eval_json("--run-dir", str(tmp_path), "--episodes", "2", *(["--stochastic"] if stochastic else []))
        assert report["episodes"] == 2
    plain = dataclasses.replace(saved, spec=msgspec.structs.replace(saved.spec, critic_full=False))
    frames = np.random.default_rng(0).normal(size=(5, saved.spec.input_dim)).astype(np.float32) * 3.0
    asymmetric, symmetric = GreedyPolicy(saved), GreedyPolicy(plain)
    for _ in range(3):  # the state carries over steps
        np.testing.assert_array_equal(asymmetric.act(frames), symmetric.act(frames))
