import gymnasium as gym
import numpy as np

from pogrl.actor.observation import GaussianNoise, Mask
from pogrl.actor.tasks import ObservationView


def test_view_shows_the_chosen_view_and_keeps_rewards() -> None:
    raw = gym.make("CartPole-v1")
    env = ObservationView(gym.make("CartPole-v1"), Mask((1,)), "partial")
    obs, raw_obs = env.reset(seed=0)[0], raw.reset(seed=0)[0]
    np.testing.assert_array_equal(obs, [raw_obs[0], 0.0, raw_obs[2], raw_obs[3]])
    a, b = env.step(1), raw.step(1)
    assert a[1:4] == b[1:4]
    assert a[0][1] == 0.0
    assert env.observation_space.shape == (4,)
    assert env.observation_space.dtype == np.float32


def test_seeded_resets_reproduce_the_noise() -> None:
    def noisy(seed: int) -> np.ndarray:
        env = ObservationView(gym.make("CartPole-v1"), GaussianNoise(0.5))
        return np.array([env.reset(seed=seed)[0], env.step(0)[0]])

    np.testing.assert_array_equal(noisy(3), noisy(3))
    assert not np.array_equal(noisy(3), noisy(4))
