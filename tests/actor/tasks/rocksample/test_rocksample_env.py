"""Known answers on RS(4,4): start (0,2), rocks 0 (3,1), 1 (2,1), 2 (1,3), 3 (1,0)."""

import gymnasium as gym
import numpy as np
import pytest

import pogrl.actor.tasks  # noqa: F401  (registers pogrl/*)
from pogrl.actor.tasks.rocksample import CANONICAL, RockSampleEnv

N, E, S, W, SAMPLE = range(5)
ALL_GOOD = [True, True, True, True]


def play(env: gym.Env, actions: list[int], rock_values: list[bool] = ALL_GOOD) -> list[tuple[float, bool, bool]]:
    env.reset(seed=0, options={"rock_values": rock_values})
    return [tuple(env.step(a)[1:4]) for a in actions]  # type: ignore[misc]


@pytest.fixture
def env() -> gym.Env:
    return gym.make("pogrl/RockSample-4-4-v0", view="full")


def test_moves_follow_the_compass(env: gym.Env) -> None:
    env.reset(seed=0)
    assert env.unwrapped.agent_position == (0, 2)  # type: ignore[attr-defined]
    for action, cell in [(N, (0, 3)), (E, (1, 3)), (S, (1, 2)), (S, (1, 1)), (W, (0, 1))]:
        assert env.step(action)[1:4] == (0.0, False, False)
        assert env.unwrapped.agent_position == cell  # type: ignore[attr-defined]


@pytest.mark.parametrize("actions", [[W], [N, N], [S, S, S]])
def test_walls_cost_100_and_end(env: gym.Env, actions: list[int]) -> None:
    outcomes = play(env, actions)
    assert outcomes[-1] == (-100.0, True, False)
    assert all(o == (0.0, False, False) for o in outcomes[:-1])


def test_the_fourth_east_leaves_the_grid_for_10(env: gym.Env) -> None:
    outcomes = play(env, [E, E, E, E])
    assert outcomes == [(0.0, False, False)] * 3 + [(10.0, True, False)]
    discounted = sum(0.95**t * reward for t, (reward, _, _) in enumerate(outcomes))
    assert discounted == pytest.approx(10 * 0.95**3) == pytest.approx(8.57375)


def test_exit_only_return_on_rs57_is_five_easts() -> None:
    env = gym.make("pogrl/RockSample-5-7-v0")
    env.reset(seed=0)
    rewards = [float(env.step(E)[1]) for _ in range(5)]
    assert rewards == [0, 0, 0, 0, 10]
    assert sum(0.95**t * r for t, r in enumerate(rewards)) == pytest.approx(8.1450625)


def test_sampling_good_then_again(env: gym.Env) -> None:
    outcomes = play(env, [E, E, S, SAMPLE, SAMPLE])  # rock 1 at (2, 1)
    assert outcomes[3] == (10.0, False, False)
    assert outcomes[4] == (-10.0, False, False)  # the sampled rock is bad now (zmdp's rule), the episode goes on


def test_sampling_bad_and_a_sampled_rock_turns_bad(env: gym.Env) -> None:
    outcomes = play(env, [E, E, S, SAMPLE], rock_values=[True, False, True, True])
    assert outcomes[3] == (-10.0, False, False)
    env.reset(seed=0, options={"rock_values": ALL_GOOD})
    for action in [E, E, S, SAMPLE]:
        obs = env.step(action)[0]
    np.testing.assert_array_equal(env.unwrapped.rock_values, [True, False, True, True])  # type: ignore[attr-defined]
    np.testing.assert_array_equal(obs[:4], [1, -1, 1, 1])


def test_sampling_an_empty_cell_costs_100(env: gym.Env) -> None:
    assert play(env, [SAMPLE]) == [(-100.0, True, False)]


def test_check_on_the_rocks_own_cell_is_exact_and_free(env: gym.Env) -> None:
    values = [True, False, True, False]
    env.reset(seed=0, options={"rock_values": values})
    for action in [E, E, S]:
        env.step(action)
    obs, reward, terminated, truncated, _ = env.step(5 + 1)  # check rock 1 at distance 0
    assert (reward, terminated, truncated) == (0.0, False, False)
    assert obs[-1] == -1.0
    assert env.step(E)[0][-1] == 0.0  # no check: 0


def test_observation_layout(env: gym.Env) -> None:
    obs, _ = env.reset(seed=0, options={"rock_values": [True, False, False, True]})
    # rock values (+1/-1), one-hot x (4), one-hot y (4), check
    np.testing.assert_array_equal(obs, [1, -1, -1, 1, 1, 0, 0, 0, 0, 0, 1, 0, 0])
    assert obs.dtype == np.float32
    assert env.observation_space.shape == (13,)
    assert env.action_space.n == 9


def test_partial_view_hides_the_rock_values_and_has_the_full_size() -> None:
    partial = gym.make("pogrl/RockSample-4-4-v0")  # view="partial" is the default
    full = gym.make("pogrl/RockSample-4-4-v0", view="full")
    p, f = partial.reset(seed=3)[0], full.reset(seed=3)[0]
    assert p.shape == f.shape == (13,)
    np.testing.assert_array_equal(p[:4], 0.0)
    np.testing.assert_array_equal(p[4:], f[4:])


def test_step_cap_truncates() -> None:
    env = gym.make("pogrl/RockSample-4-4-v0", max_steps=3)
    env.reset(seed=0)
    assert [env.step(5)[3] for _ in range(3)] == [False, False, True]


def test_unwrapped_exposes_the_board() -> None:
    env = RockSampleEnv(CANONICAL[(5, 7)])
    env.reset(seed=0)
    np.testing.assert_array_equal(env.rock_positions, CANONICAL[(5, 7)].rocks)
    assert env.rock_values.shape == (7,)
    assert env.agent_position == (0, 2)


def test_seeding_is_reproducible() -> None:
    def episode(seed: int) -> list[np.ndarray]:
        env = gym.make("pogrl/RockSample-7-8-v0", view="full")
        obs = [env.reset(seed=seed)[0]]
        obs += [env.step(5 + i % 8)[0] for i in range(30)]
        return obs

    np.testing.assert_array_equal(episode(4), episode(4))
    assert not np.array_equal(episode(4), episode(5))


def test_rs78_layout() -> None:
    env = gym.make("pogrl/RockSample-7-8-v0", view="full")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (8 + 7 + 7 + 1,)
    assert env.unwrapped.agent_position == (0, 3)


def test_exit_only_baseline_is_published_with_the_task() -> None:
    from pogrl.actor.tasks import make_task

    assert dict(make_task("rocksample-4-4").baselines)["exit-only"] == pytest.approx(10 * 0.95**3)
    assert dict(make_task("rocksample-5-7").baselines)["exit-only"] == pytest.approx(10 * 0.95**4)
