"""Ball-in-a-cup: the physics (a hanging ball, a string of the configured length), the success check,
the perturbation options, and the partial view's freeze statistics (5% per step, 5 frames)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from pogrl.actor.tasks import make_task
from pogrl.actor.tasks.ball_in_cup.env import BALL_POS, BALL_VEL, HOME, OBSERVATION_NAMES, BallInCupEnv, Dynamics


def anchor(env: BallInCupEnv) -> np.ndarray:
    return env.data.site_xpos[env._anchor].copy()


def settle(env: BallInCupEnv, steps: int = 100) -> np.ndarray:
    for _ in range(steps):
        obs, *_ = env.step(np.zeros(3))
    return obs


@pytest.mark.parametrize("length", [0.35, 0.5])
def test_the_ball_hangs_at_rest_under_the_cup(length: float) -> None:
    env = BallInCupEnv(Dynamics(string_length=length), reset_noise=0.0)
    env.reset(seed=0)
    start = env.ball_position()
    np.testing.assert_allclose(anchor(env) - start, [0.0, 0.0, length], atol=1e-3)
    obs = settle(env, 100)  # 2 s
    np.testing.assert_allclose(env.ball_position(), start, atol=0.01)
    assert np.linalg.norm(obs[BALL_VEL]) < 0.02
    np.testing.assert_allclose(obs[:3], HOME, atol=0.02)  # the position actuators hold the arm at home


@pytest.mark.parametrize("length", [0.35, 0.5])
def test_a_ball_dropped_to_the_side_swings_below_the_cup_on_a_taut_string(length: float) -> None:
    env = BallInCupEnv(Dynamics(string_length=length))
    env.reset(seed=0)
    env.place_ball(anchor(env) + np.array([0.2, 0.0, -0.1]))  # string slack: it falls, then swings
    distance, offset, depth = [], [], []
    for _ in range(200):
        env.step(np.zeros(3))
        below = anchor(env) - env.ball_position()
        distance.append(np.linalg.norm(below))
        offset.append(below[0])
        depth.append(below[2])
    assert max(distance) < length * 1.02  # the string holds it
    assert np.mean(distance[-100:]) == pytest.approx(length, rel=0.02)  # taut while it swings
    assert min(offset[-100:]) < -0.05
    assert max(offset[-100:]) > 0.05
    assert min(depth[-100:]) > 0.5 * length  # below the cup


def test_a_ball_released_beside_the_cup_falls() -> None:
    env = BallInCupEnv()
    env.reset(seed=0)
    start = anchor(env) + np.array([0.1, 0.0, 0.0])
    env.place_ball(start)
    obs, *_ = env.step(np.zeros(3))
    assert obs[BALL_VEL][2] < -0.1
    assert obs[BALL_POS][2] < start[2]


def drop_into_cup(env: BallInCupEnv, height: float = 0.15) -> list[tuple]:
    """Release the ball at rest above the cup's opening and step until the episode ends (or 30 steps)."""
    env.place_ball(env.data.site_xpos[env._cup] + np.array([0.0, 0.0, height]))
    results = []
    for _ in range(30):
        results.append(env.step(np.zeros(3)))
        if results[-1][2] or results[-1][3]:
            break
    return results


def test_a_ball_dropped_into_the_cup_is_a_success() -> None:
    env = BallInCupEnv(max_steps=200, success_bonus=50.0)
    env.reset(seed=0)
    results = drop_into_cup(env)
    _, reward, terminated, truncated, info = results[-1]
    assert terminated
    assert not truncated
    assert info["success"]
    steps_left = 200 - len(results)
    assert reward == pytest.approx(1.0 + 50.0 + steps_left, abs=0.1)  # shaping ~1, the bonus, 1 per step left
    assert not any(r[4]["success"] for r in results[:-1])


def test_a_ball_that_gets_in_from_below_is_not_a_success() -> None:
    """A fast swing can push the ball through the cup's floor in simulation; that is no catch."""
    env = BallInCupEnv()
    env.reset(seed=0)
    env.step(np.zeros(3))  # the ball hangs below the floor
    env.place_ball(env.cup_target())
    assert env.ball_in_cup()
    _, _, terminated, _, info = env.step(np.zeros(3))
    assert not terminated
    assert not info["success"]


def test_a_ball_in_a_cup_turned_over_is_not_a_success() -> None:
    env = BallInCupEnv(reset_noise=0.0)
    env.reset(seed=0)
    for _ in range(40):  # the wrist turned as far as it goes: the cup tilts past 60 degrees
        env.step(np.array([0.0, 0.0, 1.0]))
    assert env.data.site_xmat[env._cup].reshape(3, 3)[2, 2] < 0.5
    env.place_ball(env.data.site_xpos[env._cup] + env.data.site_xmat[env._cup].reshape(3, 3)[:, 2] * 0.12)
    env.place_ball(env.cup_target())  # in through the opening
    assert env.ball_in_cup()
    assert not env.success()


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.12), (0.08, 0.0, 0.03), (0.0, 0.0, -0.05)])
def test_a_ball_above_beside_or_below_the_cup_is_not_a_success(offset: tuple[float, float, float]) -> None:
    env = BallInCupEnv()
    env.reset(seed=0)
    env.place_ball(env.data.site_xpos[env._cup] + np.array(offset))
    assert not env.ball_in_cup()


def test_an_episode_without_success_is_cut_at_max_steps() -> None:
    env = BallInCupEnv(max_steps=5)
    env.reset(seed=0)
    results = [env.step(np.zeros(3)) for _ in range(5)]
    assert [r[3] for r in results] == [False] * 4 + [True]
    assert not any(r[2] for r in results)
    assert all(0.0 < r[1] < 0.2 for r in results)  # hanging: ~0.4 m from the target, small shaping reward


def test_actions_are_joint_offsets_around_home_and_can_be_delayed() -> None:
    env = BallInCupEnv(Dynamics(action_delay=2))
    env.reset(seed=0)
    desired = [env.step(np.array([1.0, -1.0, 0.5]))[0][6:9] for _ in range(3)]
    np.testing.assert_allclose(desired[0], desired[1])  # two steps of the delay: still the reset targets
    np.testing.assert_allclose(desired[2], HOME + np.array([0.6, -1.0, 0.6]))


def test_options_change_the_dynamics_of_the_task() -> None:
    env = make_task("ball-in-cup", ball_mass=0.05, joint_friction=0.2, arm_mass_scale=2.0).make_env()
    assert isinstance(env, BallInCupEnv)
    base = BallInCupEnv()
    assert env.model.body("ball").mass[0] == pytest.approx(0.05)
    assert env.model.body("forearm").mass[0] == pytest.approx(2 * base.model.body("forearm").mass[0])
    assert env.model.dof_frictionloss[:3].tolist() == pytest.approx([0.2] * 3)
    with pytest.raises(ValueError, match="string_length"):
        make_task("ball-in-cup", string_length=-1.0)


def test_partial_view_has_no_ball_velocity_and_keeps_the_rest() -> None:
    env = gym.make("pogrl/BallInCup-v0", view="full")
    partial_env = gym.make("pogrl/BallInCup-v0", view="partial")
    full, partial = env.reset(seed=3)[0], partial_env.reset(seed=3)[0]
    assert full.shape == partial.shape == (len(OBSERVATION_NAMES),)
    np.testing.assert_array_equal(partial[BALL_VEL], 0.0)
    np.testing.assert_array_equal(partial[:12], full[:12])
    assert make_task("ball-in-cup").observation_names == OBSERVATION_NAMES


def test_freeze_statistics_match_five_percent_for_five_frames() -> None:
    """The ball position of the partial view freezes at 5% per fresh step, for exactly 5 frames."""
    model = make_task("ball-in-cup").make_observation_model()
    rng = np.random.default_rng(0)
    steps = 20_000
    frozen = np.zeros(steps, bool)
    full = np.zeros(len(OBSERVATION_NAMES), np.float32)
    previous_shown = None
    for t in range(steps):
        full[:] = t  # every entry changes every step, so a repeat of the last shown value is a freeze
        _, partial = (model.reset if t == 0 else model.step)(full, rng)
        shown = partial[BALL_POS].copy()
        frozen[t] = previous_shown is not None and bool(np.all(shown == previous_shown))
        if not frozen[t]:
            np.testing.assert_array_equal(shown, t)  # fresh frames show the current position
        np.testing.assert_array_equal(partial[:9], t)  # joints are never frozen
        previous_shown = shown
    starts = np.flatnonzero(frozen[1:] & ~frozen[:-1]) + 1
    ends = np.flatnonzero(frozen[:-1] & ~frozen[1:]) + 1
    lengths = ends - starts[: len(ends)]
    assert set(lengths.tolist()) == {5}  # every freeze lasts 5 frames
    opportunities = np.count_nonzero(~frozen[:-1] & np.r_[True, ~frozen[:-2]])  # a fresh step after a fresh one
    assert len(starts) / opportunities == pytest.approx(0.05, rel=0.15)
    assert frozen.mean() == pytest.approx(0.05 * 5 / (0.05 * 5 + 1), rel=0.15)  # the long-run frozen share: 20%


def test_an_unstable_simulation_cuts_the_episode() -> None:
    env = BallInCupEnv()
    env.reset(seed=0)
    env.data.qvel[env._qvel[1]] = 1e12  # MuJoCo finds a bad acceleration, warns and resets its state
    _, reward, terminated, truncated, info = env.step(np.zeros(3))
    assert truncated
    assert not terminated
    assert info["unstable"]
    assert reward == 0.0
