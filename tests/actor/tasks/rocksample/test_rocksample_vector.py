import numpy as np
import pytest

from pogrl.actor.tasks.rocksample import CANONICAL, RockSampleEnv, RockSampleLayout, VectorRockSample, check_accuracy

# Agent at (0, 0); rocks at distances 0, 10, 20, 40 and 50.
FAR = RockSampleLayout(size=41, start=(0, 0), rocks=((0, 0), (10, 0), (0, 20), (40, 0), (30, 40)))
DISTANCES = [0.0, 10.0, 20.0, 40.0, 50.0]


def test_check_accuracy_formula() -> None:
    np.testing.assert_allclose(check_accuracy(DISTANCES), [1.0, (1 + 2**-0.5) / 2, 0.75, 0.625, (1 + 2**-2.5) / 2])


@pytest.mark.parametrize("rock", range(5))
def test_checks_report_the_truth_at_the_stated_rate(rock: int) -> None:
    boards, rng = 20_000, np.random.default_rng(rock)
    game = VectorRockSample(FAR, boards, max_steps=10)
    game.reset(rng)
    truth = np.where(game.good[:, rock], 1.0, -1.0)
    obs, rewards, terminated, _ = game.step(np.full(boards, 5 + rock), rng)
    assert not rewards.any()
    assert not terminated.any()
    correct = (obs[:, -1] == truth).mean()
    # binomial s.e. <= sqrt(0.25 / 20000) = 0.0035; tolerance 0.015 (> 4 s.e.)
    assert correct == pytest.approx(check_accuracy(DISTANCES[rock]), abs=0.015)


def test_rocks_are_good_with_probability_half() -> None:
    game = VectorRockSample(CANONICAL[(5, 7)], 10_000, max_steps=10)
    game.reset(np.random.default_rng(0))
    assert game.good.mean() == pytest.approx(0.5, abs=0.01)  # 70k draws: s.e. 0.0019


def test_resetting_some_boards_leaves_the_others() -> None:
    rng = np.random.default_rng(0)
    game = VectorRockSample(CANONICAL[(4, 4)], 3, max_steps=10)
    game.reset(rng)
    game.step(np.array([1, 1, 1]), rng)
    game.reset(rng, np.array([False, True, False]))
    np.testing.assert_array_equal(game.position, [[1, 2], [0, 2], [1, 2]])
    np.testing.assert_array_equal(game.steps, [1, 0, 1])


def test_bad_actions_are_rejected() -> None:
    game = VectorRockSample(CANONICAL[(4, 4)], 2, max_steps=10)
    game.reset(np.random.default_rng(0))
    with pytest.raises(ValueError, match="actions"):
        game.step(np.array([0, 9]), np.random.default_rng(0))


def test_boards_match_independent_single_envs() -> None:
    # The vector steps each board exactly as one RockSampleEnv would, reward for reward.
    rng = np.random.default_rng(11)
    actions = rng.integers(0, 9, (60, 8))
    game = VectorRockSample(CANONICAL[(4, 4)], 8, max_steps=100)
    game.reset(rng, rock_values=np.ones(4, dtype=bool))
    totals = np.zeros(8)
    alive = np.ones(8, dtype=bool)
    for row in actions:
        _, rewards, terminated, truncated = game.step(row, rng)
        totals += np.where(alive, rewards, 0.0)
        alive &= ~(terminated | truncated)
    for board in range(8):
        env = RockSampleEnv()
        env.reset(seed=0, options={"rock_values": [True] * 4})
        total = 0.0
        for action in actions[:, board]:
            _, reward, terminated, truncated, _ = env.step(action)
            total += reward
            if terminated or truncated:
                break
        assert total == totals[board]


def test_layout_validation_names_the_problem() -> None:
    with pytest.raises(ValueError, match="off the 3x3 grid"):
        RockSampleLayout(size=3, start=(0, 0), rocks=((3, 0),))
    with pytest.raises(ValueError, match="share a cell"):
        RockSampleLayout(size=3, start=(0, 0), rocks=((1, 1), (1, 1)))


@pytest.mark.parametrize("seed", range(3))
def test_the_single_board_path_equals_the_vectorized_rules(seed: int) -> None:
    # One board takes a plain-Python path; it must match the numpy path draw for draw.
    layout = CANONICAL[(5, 7)]
    one, many = VectorRockSample(layout, 1, max_steps=30), VectorRockSample(layout, 1, max_steps=30)
    rng_one, rng_many = np.random.default_rng(seed), np.random.default_rng(seed)
    actions = np.random.default_rng(100 + seed).integers(0, one.num_actions, 400)
    np.testing.assert_array_equal(one.reset(rng_one), many.reset(rng_many))
    for action in actions:
        a = one.step(np.array([action]), rng_one)
        b = many._step_many(np.array([action]), rng_many)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        if a[2][0] or a[3][0]:
            np.testing.assert_array_equal(one.reset(rng_one), many.reset(rng_many))
