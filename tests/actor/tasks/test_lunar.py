import gymnasium as gym
import numpy as np
import pytest

import pogrl.actor.tasks  # noqa: F401  (registers pogrl/*)
from pogrl.actor.tasks.lunar import blind_band, world_y

H = 400 / 30
FREE_FALL = np.array([-1.0, 0.0], dtype=np.float32)  # main engine off, no side engine


def test_band_in_observation_units() -> None:
    # obs[1] = (y - (H/4 + 18/30)) / (H/2): H/2 -> 0.41, 3H/4 (the default) -> 0.91, 5H/8 -> 0.66
    band = blind_band()
    assert (band.dim, band.low, band.high) == (1, pytest.approx(0.41), pytest.approx(0.91))
    assert blind_band(5 / 8).high == pytest.approx(0.66)


def test_world_y_is_the_landers_position() -> None:
    env = gym.make("LunarLander-v3", continuous=True)
    obs, _ = env.reset(seed=2)
    for _ in range(60):
        assert world_y(float(obs[1])) == pytest.approx(env.unwrapped.lander.position.y, abs=1e-5)  # type: ignore[attr-defined]
        obs = env.step(FREE_FALL)[0]


def falling_episode(block_high: float = 3 / 4) -> tuple[list[float], np.ndarray, np.ndarray, list[float]]:
    """World y, full and partial views and rewards of a free fall, seed 0."""
    partial_env = gym.make("pogrl/LunarLander-POMDP-v0", block_high=block_high)
    full_env = gym.make("pogrl/LunarLander-POMDP-v0", view="full", block_high=block_high)
    ys, fulls, partials, rewards = [], [full_env.reset(seed=0)[0]], [partial_env.reset(seed=0)[0]], []
    ys.append(full_env.unwrapped.lander.position.y)  # type: ignore[attr-defined]
    for _ in range(1000):
        full, reward, terminated, _, _ = full_env.step(FREE_FALL)
        partial, partial_reward, partial_terminated, _, _ = partial_env.step(FREE_FALL)
        assert (partial_reward, partial_terminated) == (reward, terminated)  # the true state decides
        ys.append(full_env.unwrapped.lander.position.y)  # type: ignore[attr-defined]
        fulls.append(full), partials.append(partial), rewards.append(float(reward))
        if terminated:
            break
    return ys, np.array(fulls), np.array(partials), rewards


@pytest.mark.parametrize("block_high", [5 / 8, 3 / 4])
def test_blind_band_freezes_and_flags(block_high: float) -> None:
    ys, full, partial, _ = falling_episode(block_high)
    assert full.shape[1] == partial.shape[1] == 9
    np.testing.assert_array_equal(full[:, 8], 1.0)
    inside = np.array([H / 2 < y < block_high * H for y in ys])
    assert inside.sum() >= 5
    assert (~inside[: np.argmax(inside)]).all()
    assert not inside[-1]
    np.testing.assert_array_equal(partial[:, 8], np.where(inside, -1.0, 1.0))
    for t in range(len(ys)):
        if inside[t]:
            last_outside = max(s for s in range(t) if not inside[s])
            np.testing.assert_array_equal(partial[t, :8], full[last_outside, :8])
        else:
            np.testing.assert_array_equal(partial[t], full[t])


def test_full_view_is_the_raw_observation_with_the_reward_unchanged() -> None:
    raw = gym.make("LunarLander-v3", continuous=True)
    ours = gym.make("pogrl/LunarLander-POMDP-v0", view="full")
    np.testing.assert_array_equal(raw.reset(seed=5)[0], ours.reset(seed=5)[0][:8])
    for _ in range(20):
        a, b = raw.step(FREE_FALL), ours.step(FREE_FALL)
        np.testing.assert_array_equal(a[0], b[0][:8])
        assert a[1:4] == b[1:4]


def test_episodes_are_capped_at_1000_steps() -> None:
    env = gym.make("pogrl/LunarLander-POMDP-v0")
    assert env.unwrapped.spec is not None
    wrapped = env.get_wrapper_attr("env")
    while not isinstance(wrapped, gym.wrappers.TimeLimit):
        wrapped = wrapped.env
    assert wrapped._max_episode_steps == 1000


def test_noisy_lunarlander_adds_sigma_03_noise_to_every_dim() -> None:
    full_env = gym.make("pogrl/Noisy-LunarLander-v0", view="full")
    partial_env = gym.make("pogrl/Noisy-LunarLander-v0")
    diffs = []
    for seed in range(3):
        full, partial = full_env.reset(seed=seed)[0], partial_env.reset(seed=seed)[0]
        assert full.shape == partial.shape == (8,)
        diffs.append(partial - full)
        for _ in range(1000):
            full, _, done, _, _ = full_env.step(FREE_FALL)
            partial = partial_env.step(FREE_FALL)[0]
            diffs.append(partial - full)
            if done:
                break
    noise = np.array(diffs)
    assert len(noise) > 150
    # >= 150 draws per dim: s.e. of the mean <= 0.025, of the sd <= 0.018; pooled over 8 dims
    # (>= 1200 draws) s.e. 0.009 and 0.006; tolerances 0.03 pooled, 0.1 per dim
    assert noise.mean() == pytest.approx(0.0, abs=0.03)
    assert noise.std() == pytest.approx(0.3, abs=0.03)
    np.testing.assert_allclose(noise.std(axis=0), 0.3, atol=0.1)
