"""benchmarks/bench_end_to_end.py and the SB3 settings it derives (benchmarks/peers_sb3.py): SB3 gets our
config's work, pogrl's wall time splits into phases that add up, and --write-docs keeps the other rows."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest
import torch

from pogrl.learner.ppo import PPOConfig
from pogrl.learner.sac import SACConfig

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
needs_sb3 = pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None,
                               reason="Stable-Baselines3 is not installed (pip install -e '.[peers]')")


def _module(name: str) -> ModuleType:
    if name not in sys.modules:  # dataclasses look their module up there
        spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
        assert spec is not None
        assert spec.loader is not None
        sys.modules[name] = module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    return sys.modules[name]


def _side(summary: dict[str, Any], records: list[dict[str, Any]], wall_s: float) -> Any:
    bench = _module("bench_end_to_end")
    return bench.Side(wall_s, None, 0, {"summary": summary, "records": records})


def test_on_policy_phases_add_up_to_the_wall_time() -> None:
    # the learner starts 3 s after the launch, takes its first sample at 4 s; two updates of 1 s end at
    # its 5 s and 8 s (so 8 s and 11 s after the launch); the command exits at 12 s
    records = [{"time/wall_s": 5.0, "time/update_s": 1.0}, {"time/wall_s": 8.0, "time/update_s": 1.0}]
    summary = {"time_to_first_sample_s": 4.0, "time_to_first_update_s": 8.0}
    phases = _module("bench_end_to_end").where_pogrl_went(_side(summary, records, 12.0))
    assert phases == {"start-up": 4.0, "collecting": 5.0, "updates": 2.0, "after the last update": 1.0}
    assert sum(phases.values()) == 12.0


def test_off_policy_phases_split_at_the_first_iteration() -> None:
    # the learner starts 2 s after the launch (its first record, at its 10 s, closes the first iteration at
    # 12 s, the summary's first update); its last record at its 20 s is at 22 s; the command exits at 24 s
    records = [{"time/wall_s": 10.0, "time/iteration_s": 4.0, "updates_per_s": 50.0},
               {"time/wall_s": 20.0, "time/iteration_s": 10.0, "updates_per_s": 100.0}]
    summary = {"time_to_first_sample_s": 4.0, "time_to_first_update_s": 12.0}
    phases = _module("bench_end_to_end").where_pogrl_went(_side(summary, records, 24.0))
    # the first iteration's rate includes the wait for learning_starts: left out of the median
    assert phases == {"start-up": 4.0, "to the first iteration": 8.0, "the other iterations": 10.0,
                      "after the last update": 2.0, "updates/s (median)": 100.0}


def test_a_run_without_an_update_is_start_up_and_the_rest() -> None:
    phases = _module("bench_end_to_end").where_pogrl_went(_side({"time_to_first_sample_s": 3.0}, [], 5.0))
    assert phases == {"start-up": 3.0, "rest": 2.0}


TABLE = """# Performance

## Current

| benchmark | goal | latest | met | load | command |
|---|---|---|---|---|---|
| one | 1 | 2 | yes | 1.0 | `a` |
| two | 1 | 2 | no | 1.0 | `b` |

## History
"""


def test_the_current_row_is_added_once_then_replaced_and_the_others_are_kept() -> None:
    bench = _module("bench_end_to_end")
    first = bench.current_row(TABLE, f"{bench.ROW_KEY} first | x |")
    assert first.splitlines()[8] == f"{bench.ROW_KEY} first | x |"  # right after the last row
    again = bench.current_row(first, f"{bench.ROW_KEY} second | y |")
    assert again == first.replace("first | x", "second | y")
    assert "| one | 1 | 2 | yes | 1.0 | `a` |" in again
    assert "| two | 1 | 2 | no | 1.0 | `b` |" in again


def test_unknown_tasks_are_named_before_anything_runs(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        _module("bench_end_to_end").parse_args(["--tasks", "cartpole,pong"])
    assert "unknown task 'pong'" in capsys.readouterr().err


def _linear_widths(module: Any) -> list[int]:
    return [layer.out_features for layer in module.modules() if isinstance(layer, torch.nn.Linear)]


@needs_sb3
def test_sb3_ppo_gets_our_batch_minibatch_epochs_networks_and_env() -> None:
    peers = _module("peers_sb3")
    config = PPOConfig(batch_steps=256, minibatches=8, epochs=3, lr=1e-3, hidden=(16, 8), clip=0.3)
    run = peers.MatchedRun(task="cartpole", mask="1,3", view="partial", history=4, envs=4, settings=config,
                           steps=256, seed=0)
    model = peers.matched_model(run, peers.EpisodeTally(None))
    env = model.get_env()
    assert (model.n_steps * env.num_envs, model.batch_size, model.n_epochs) == (256, 32, 3)
    assert model.learning_rate == 1e-3
    assert model.clip_range(1.0) == pytest.approx(0.3)
    assert _linear_widths(model.policy.mlp_extractor.policy_net) == [16, 8]
    assert _linear_widths(model.policy.mlp_extractor.value_net) == [16, 8]
    assert isinstance(model.policy.mlp_extractor.policy_net[1], torch.nn.Tanh)
    env.reset()
    for _ in range(5):
        obs, *_ = env.step(np.ones(4, dtype=np.int64))
    frames = obs.reshape(4, 4, 1 + 4 + 2)  # our history: 4 frames of [flag, observation, previous action]
    assert (frames[:, :, 1 + 1] == 0).all()  # the masked velocities
    assert (frames[:, :, 1 + 3] == 0).all()
    assert (frames[:, :, 1 + 2] != 0).any()  # the pole's angle is shown
    env.close()


@needs_sb3
def test_sb3_sac_gets_one_gradient_step_per_sample_and_our_replay() -> None:
    peers = _module("peers_sb3")
    config = SACConfig(batch_size=32, buffer_size=1000, learning_starts=64, hidden=(32, 16), init_alpha=0.5)
    run = peers.MatchedRun(task="gym:Pendulum-v1", mask="2", view="partial", history=4, envs=4, settings=config,
                           steps=256, seed=0)
    model = peers.matched_model(run, peers.EpisodeTally(None))
    assert (model.gradient_steps, model.train_freq.frequency, model.batch_size) == (4, 1, 32)
    assert (model.buffer_size, model.learning_starts, model.tau) == (1000, 64, config.tau)
    assert float(model.log_ent_coef.detach().exp()) == pytest.approx(0.5)
    assert model.target_entropy == -1.0
    assert _linear_widths(model.actor.latent_pi) == [32, 16]
    assert model.get_env().observation_space.shape == (4 * (1 + 3 + 1),)
    model.get_env().close()


def test_settings_without_an_sb3_counterpart_are_refused() -> None:
    peers = _module("peers_sb3")
    with pytest.raises(ValueError, match="does not split"):
        peers.sb3_ppo_kwargs(PPOConfig(batch_steps=2048), 3)
    with pytest.raises(ValueError, match="obs_norm"):
        peers.sb3_ppo_kwargs(PPOConfig(obs_norm=True), 8)
    with pytest.raises(ValueError, match="whole gradient steps"):
        peers.sb3_sac_kwargs(SACConfig(updates_per_step=0.5), 3)
