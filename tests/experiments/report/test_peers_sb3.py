"""benchmarks/peers_sb3.py: a few hundred steps of each peer, then `pogrl report` shows them as peers."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from pogrl.experiments.report import load_experiment, rows

SCRIPT = Path(__file__).resolve().parents[3] / "benchmarks" / "peers_sb3.py"
needs_sb3 = pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None,
                               reason="Stable-Baselines3 is not installed (pip install -e '.[peers]')")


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
    (["--seeds", "2", "--first-seed", "2"], "--first-seed 2 must lie in 0..1"),
    (["--first-seed", "-1"], "--first-seed -1 must lie in 0..0"),
    (["--algos", "ppo,trpo", "--no-grad-clip"], "trpo does not clip its gradient norm"),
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


def _normalised_hopper(**flags: bool) -> tuple[Any, Any]:
    """A 2-environment Hopper vector behind VecNormalize with the given Options flags, and its tally."""
    from stable_baselines3.common.vec_env import VecNormalize

    peers = _peers()
    tally = peers.EpisodeTally(discount=None)
    options = peers.Options(out=Path("unused"), history=4, quick=True, log_every=64, envs=2, **flags)
    env = peers.make_vec_env("hopper", "partial", 4, options, tally)
    assert isinstance(env, VecNormalize)
    return env, tally


def _random_steps(env: Any, seed: int, steps: int) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Uniform random Hopper actions on a 2-environment vector: (observation, reward) as the learner sees them."""
    env.seed(seed)
    env.reset()
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        obs, reward, _, _ = env.step(rng.uniform(-1, 1, (2, 3)).astype(np.float32))
        yield obs, reward


def _counted_returns_are_raw(env: Any, tally: Any, raw_rewards: float) -> None:
    still_open = sum(log._total for log in env.venv.envs)  # the episodes each environment has not finished
    assert sum(tally.returns) == pytest.approx(raw_rewards - still_open, rel=1e-6)


@needs_sb3
def test_obs_norm_standardises_the_input_and_leaves_the_counted_rewards_raw() -> None:
    env, tally = _normalised_hopper(obs_norm=True)
    rewards = 0.0
    for obs, reward in _random_steps(env, seed=3, steps=150):
        raw = env.get_original_obs()
        expected = np.clip((raw - env.obs_rms.mean) / np.sqrt(env.obs_rms.var + env.epsilon), -5, 5)
        np.testing.assert_allclose(obs, expected, rtol=1e-5, atol=1e-5)
        np.testing.assert_array_equal(reward, env.get_original_reward())
        rewards += float(reward.sum())
    assert env.obs_rms.count == pytest.approx(2 * (1 + 150), abs=0.01)  # both resets and every step count
    assert np.abs(obs).max() <= 5.0
    assert tally.samples == 300
    assert tally.episodes > 0  # random actions topple the hopper within 150 steps
    _counted_returns_are_raw(env, tally, rewards)
    env.close()


@needs_sb3
def test_obs_norm_runs_get_a_row_of_their_own(tmp_path: Path) -> None:
    _peers().main(["--out", str(tmp_path), "--tasks", "rocksample-4-4", "--algos", "ppo", "--steps", "128",
                   "--quick", "--log-every", "64", "--obs-norm"])
    summary = json.loads((tmp_path / "rocksample-4-4/sb3-ppo-partial-obsnorm/seed-0/summary.json").read_text())
    assert (summary["obs_norm"], summary["global_samples"]) == (True, 128)
    (row,) = rows(load_experiment(tmp_path))
    assert (row.group.algo, row.group.obs, row.group.override, row.group.peer) == ("ppo", "partial", "obsnorm", "sb3")
    assert "obsnorm" in row.label


@needs_sb3
def test_reward_norm_scales_what_the_learner_sees_and_leaves_the_counted_returns_raw() -> None:
    env, tally = _normalised_hopper(reward_norm=True)
    assert (env.norm_obs, env.norm_reward, env.gamma) == (False, True, 0.99)
    raw_sum = 0.0
    for obs, reward in _random_steps(env, seed=5, steps=100):
        raw = env.get_original_reward()
        expected = np.clip(raw / np.sqrt(env.ret_rms.var + env.epsilon), -env.clip_reward, env.clip_reward)
        np.testing.assert_allclose(reward, expected, rtol=1e-5)
        np.testing.assert_array_equal(obs, env.get_original_obs())  # the input is left as it is
        raw_sum += float(raw.sum())
    assert not np.allclose(reward, env.get_original_reward())
    assert tally.episodes > 0
    _counted_returns_are_raw(env, tally, raw_sum)
    env.close()


@needs_sb3
def test_reward_norm_runs_get_a_row_of_their_own(tmp_path: Path) -> None:
    _peers().main(["--out", str(tmp_path), "--tasks", "rocksample-4-4", "--algos", "ppo", "--steps", "128",
                   "--quick", "--log-every", "64", "--obs-norm", "--reward-norm"])
    run = tmp_path / "rocksample-4-4/sb3-ppo-partial-obsnorm-rewnorm/seed-0"
    summary = json.loads((run / "summary.json").read_text())
    assert (summary["obs_norm"], summary["reward_norm"], summary["global_samples"]) == (True, True, 128)
    assert json.loads((run / "config.json").read_text())["reward_norm"] is True
    (row,) = rows(load_experiment(tmp_path))
    assert (row.group.algo, row.group.obs, row.group.override) == ("ppo", "partial", "obsnorm-rewnorm")


@needs_sb3
def test_no_grad_clip_lifts_ppos_clip_and_first_seed_skips_the_seeds_before_it(tmp_path: Path) -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv

    peers = _peers()
    env = DummyVecEnv([lambda: gym.make("CartPole-v1")])
    assert peers.make_model("ppo", "hopper", env, 0, quick=True).max_grad_norm == 0.5  # SB3's clip
    assert peers.make_model("ppo", "hopper", env, 0, quick=True, grad_clip=False).max_grad_norm == float("inf")
    assert peers.make_model("ppo-lstm", "hopper", env, 0, quick=True, grad_clip=False).max_grad_norm == float("inf")
    peers.main(["--out", str(tmp_path), "--tasks", "rocksample-4-4", "--algos", "ppo", "--steps", "128", "--quick",
                "--log-every", "64", "--obs-norm", "--no-grad-clip", "--first-seed", "1", "--seeds", "2"])
    method = tmp_path / "rocksample-4-4/sb3-ppo-partial-obsnorm-noclip"
    assert sorted(p.name for p in method.iterdir()) == ["seed-1"]
    summary = json.loads((method / "seed-1/summary.json").read_text())
    assert (summary["seed"], summary["grad_clip"], summary["global_samples"]) == (1, False, 128)
    (row,) = rows(load_experiment(tmp_path))
    assert (row.group.algo, row.group.override, row.stat.n) == ("ppo", "obsnorm-noclip", 1)
