import gymnasium as gym
import numpy as np
import pytest

from pogrl.actor.tasks import ENVIRONMENTS, register_environments


def test_every_task_is_registered_and_registration_is_idempotent() -> None:
    before = {env_id: gym.registry[env_id] for env_id in ENVIRONMENTS}  # registered on import
    register_environments()
    assert all(gym.registry[env_id] is spec for env_id, spec in before.items())
    assert {
        "pogrl/RockSample-4-4-v0",
        "pogrl/LunarLander-POMDP-v0",
        "pogrl/Noisy-LunarLander-v0",
        "pogrl/Hopper-POMDP-v0",
        "pogrl/InvertedDoublePendulum-POMDP-v0",
        "pogrl/BallInCup-v0",
    } <= set(ENVIRONMENTS)
    assert len(ENVIRONMENTS) == 12


@pytest.mark.parametrize("env_id", sorted(ENVIRONMENTS))
def test_registered_envs_pass_gymnasiums_checker(env_id: str) -> None:
    env = gym.make(env_id, history_length=2)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs = env.step(env.action_space.sample())[0]
    assert obs.shape == env.observation_space.shape


def test_view_option_is_validated() -> None:
    with pytest.raises(ValueError, match="view"):
        gym.make("pogrl/Hopper-POMDP-v0", view="both")


def test_full_and_partial_differ_only_in_the_masked_dims() -> None:
    full = gym.make("pogrl/Swimmer-POMDP-v0", view="full").reset(seed=0)[0]
    partial = gym.make("pogrl/Swimmer-POMDP-v0", view="partial").reset(seed=0)[0]
    np.testing.assert_array_equal(partial[[0, 6, 7]], full[[0, 6, 7]])
    np.testing.assert_array_equal(partial[1:6], 0.0)
