"""SAC's warm-up default is SB3's; the masked MuJoCo tasks take RL Zoo's, unless the run says otherwise."""

from __future__ import annotations

import inspect

import pytest

from pogrl.learner.sac import SACConfig
from pogrl.services.config.settings import build_config


def test_the_default_warm_up_is_sb3s() -> None:
    sb3_sac = pytest.importorskip("stable_baselines3").SAC
    assert SACConfig().learning_starts == inspect.signature(sb3_sac).parameters["learning_starts"].default == 100


@pytest.mark.parametrize(("task", "starts", "presets"), [
    ("hopper", 10_000, ["sac/mujoco-warmup"]), ("walker2d", 10_000, ["sac/mujoco-warmup"]),
    ("gym:Pendulum-v1", 100, []), ("lunarlander-pomdp", 100, []),
])
def test_the_mujoco_tasks_warm_up_for_10k_steps(task: str, starts: int, presets: list[str]) -> None:
    config = build_config({"task": task, "algo": "sac"})
    assert (config.sac.learning_starts, config.presets) == (starts, presets)


def test_a_warm_up_the_run_sets_wins_over_the_preset() -> None:
    assert build_config({"task": "hopper", "algo": "sac", "sac": {"learning_starts": 500}}).sac.learning_starts == 500
    assert build_config({"task": "hopper", "algo": "sac", "presets": []}).sac.learning_starts == 100
