"""The RockSample VectorEnv autoresets as SyncVectorEnv does and plays by the same rules."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from pogrl.actor.core import ActorCore, ActorSettings
from pogrl.actor.tasks import make_task
from pogrl.actor.tasks.rocksample import CANONICAL, RockSampleEnv
from pogrl.actor.tasks.rocksample.vector_env import RockSampleVectorEnv
from tests.actor.test_core import make_policy

EAST, WEST, SAMPLE = 1, 3, 4


def test_an_exit_returns_the_final_observation_and_restarts_the_board() -> None:
    envs = RockSampleVectorEnv(CANONICAL[(4, 4)], max_steps=100, num_envs=2)
    start, _ = envs.reset(seed=3)
    for _ in range(3):
        _, _, terminated, _, infos = envs.step(np.array([EAST, 5]))  # board 1 checks rock 0
        assert not terminated.any()
        assert not infos
    obs, rewards, terminated, _, infos = envs.step(np.array([EAST, WEST]))  # board 1: x 0 -> wall
    np.testing.assert_array_equal(terminated, [True, True])
    np.testing.assert_array_equal(rewards, [10.0, -100.0])
    np.testing.assert_array_equal(infos["_final_obs"], [True, True])
    size, k = 4, 4
    assert infos["final_obs"][0][k + 3] == 1.0  # it ended at x = 3
    np.testing.assert_array_equal(obs[:, k : k + size], start[:, k : k + size])  # both back at the start


def test_the_step_cap_truncates_every_board() -> None:
    envs = RockSampleVectorEnv(CANONICAL[(4, 4)], max_steps=5, num_envs=3)
    envs.reset(seed=0)
    for step in range(5):
        _, _, terminated, truncated, infos = envs.step(np.full(3, 5))
        assert not terminated.any()
        assert truncated.all() == (step == 4)
    assert infos["_final_obs"].all()


def test_spaces_are_those_of_the_single_environment() -> None:
    envs = RockSampleVectorEnv(CANONICAL[(5, 7)], max_steps=100, num_envs=4)
    single = RockSampleEnv(CANONICAL[(5, 7)])
    assert envs.single_observation_space == single.observation_space
    assert envs.single_action_space == single.action_space
    assert envs.observation_space.shape == (4, *single.observation_space.shape)


def _random_policy_returns(envs: gym.vector.VectorEnv, episodes: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    returns: list[float] = []
    running = np.zeros(envs.num_envs)
    envs.reset(seed=[seed * 100 + i for i in range(envs.num_envs)])
    while len(returns) < episodes:
        actions = rng.integers(0, int(envs.single_action_space.n), envs.num_envs)  # type: ignore[attr-defined]
        _, rewards, terminated, truncated, _ = envs.step(actions)
        running += rewards
        for i in np.flatnonzero(terminated | truncated):
            returns.append(running[i])
            running[i] = 0.0
    return np.array(returns)


def test_a_random_policy_scores_the_same_as_on_sync_vector_env() -> None:
    layout = CANONICAL[(4, 4)]
    ours = _random_policy_returns(RockSampleVectorEnv(layout, 100, 16), 6000, seed=1)
    sync = gym.vector.SyncVectorEnv([lambda: RockSampleEnv(layout) for _ in range(16)],
                                    autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    reference = _random_policy_returns(sync, 6000, seed=2)
    standard_error = np.hypot(ours.std() / np.sqrt(len(ours)), reference.std() / np.sqrt(len(reference)))
    assert abs(ours.mean() - reference.mean()) < 4 * standard_error
    for value in (10.0, -100.0, -90.0):  # exit, wall or empty sample, good rock then a wall
        assert (np.isclose(ours, value).mean() - np.isclose(reference, value).mean()) == pytest.approx(0.0, abs=0.02)


def test_the_actor_core_steps_the_vector_env() -> None:
    task = make_task("rocksample-4-4")
    core = ActorCore(task, ActorSettings("run", "a0", num_envs=8, chunk_rows=16))
    assert isinstance(core.envs, RockSampleVectorEnv)
    chunks = [chunk for _ in range(50) for chunk in core.step(make_policy(core), 0.5)]
    chunks += core.flush(0)
    assert core.env_steps == 400
    assert sum(c.n_new for c in chunks) == 400  # every step is in exactly one chunk
    episodes_ended = sum(bool(c.terminated.to_numpy()[-1] or c.truncated.to_numpy()[-1]) for c in chunks)
    assert episodes_ended > 20  # a random policy walks into walls and empty samples quickly
