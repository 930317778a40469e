"""The algorithm packages re-export their agents lazily: each name of `__all__` is the object of its home module,
and an unknown name is an AttributeError, as for any module."""

from __future__ import annotations

import importlib

import pytest

PACKAGES = ["ppo", "ppo_lstm", "copos", "trpo", "sac", "trust_region"]


@pytest.mark.parametrize("name", PACKAGES)
def test_every_exported_name_is_its_home_modules_object(name: str) -> None:
    package = importlib.import_module(f"pogrl.learner.{name}")
    for export in package.__all__:
        value = getattr(package, export)
        home = importlib.import_module(getattr(value, "__module__", package.__name__))
        assert getattr(home, export, value) is value, export


def test_the_import_paths_callers_use_still_work() -> None:
    from pogrl.learner.ppo import PPO, PPOConfig
    from pogrl.learner.ppo import agent as ppo_agent
    from pogrl.learner.sac import SAC, SACConfig
    from pogrl.learner.sac import agent as sac_agent

    assert PPO is ppo_agent.PPO
    assert SAC is sac_agent.SAC
    assert PPOConfig().batch_steps > 0
    assert SACConfig().replay_mode == "insert"


@pytest.mark.parametrize("name", PACKAGES)
def test_an_unknown_name_is_an_attribute_error(name: str) -> None:
    package = importlib.import_module(f"pogrl.learner.{name}")
    with pytest.raises(AttributeError, match="no_such_thing"):
        package.no_such_thing  # noqa: B018
    assert not hasattr(package, "no_such_thing")
