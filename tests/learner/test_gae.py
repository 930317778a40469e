"""GAE: hand-computed answers, and the lambda = 1 / lambda = 0 limits."""

from __future__ import annotations

import numpy as np
import pytest

from pogrl.learner.gae import gae

REWARDS = np.array([1.0, 2.0, 3.0])
VALUES = np.array([0.5, 1.0, 1.5])
LAST_VALUE = 2.0
GAMMA, LAM = 0.9, 0.8


def test_terminated_segment_known_answer() -> None:
    # deltas: 1 + .9*1 - .5 = 1.4, 2 + .9*1.5 - 1 = 2.35, 3 + 0 - 1.5 = 1.5 (no bootstrap)
    # A2 = 1.5, A1 = 2.35 + .72*1.5 = 3.43, A0 = 1.4 + .72*3.43 = 3.8696
    adv, ret = gae(REWARDS, VALUES, LAST_VALUE, True, GAMMA, LAM)
    np.testing.assert_allclose(adv, [3.8696, 3.43, 1.5], rtol=1e-6)
    np.testing.assert_allclose(ret, [4.3696, 4.43, 3.0], rtol=1e-6)
    assert adv.dtype == np.float32
    assert ret.dtype == np.float32


def test_truncated_or_cut_segment_bootstraps_with_last_value() -> None:
    # last delta: 3 + .9*2 - 1.5 = 3.3; A1 = 2.35 + .72*3.3 = 4.726; A0 = 1.4 + .72*4.726 = 4.80272
    adv, ret = gae(REWARDS, VALUES, LAST_VALUE, False, GAMMA, LAM)
    np.testing.assert_allclose(adv, [4.80272, 4.726, 3.3], rtol=1e-6)
    np.testing.assert_allclose(ret, [5.30272, 5.726, 4.8], rtol=1e-6)


def test_terminated_ignores_last_value() -> None:
    a, _ = gae(REWARDS, VALUES, 0.0, True, GAMMA, LAM)
    b, _ = gae(REWARDS, VALUES, 123.0, True, GAMMA, LAM)
    np.testing.assert_array_equal(a, b)


def _discounted_returns(rewards: np.ndarray, bootstrap: float, gamma: float) -> np.ndarray:
    out = np.empty(len(rewards))
    running = bootstrap
    for t in range(len(rewards) - 1, -1, -1):
        running = rewards[t] + gamma * running
        out[t] = running
    return out


@pytest.mark.parametrize("terminated", [True, False])
def test_lambda_one_is_monte_carlo_return_minus_value(terminated: bool) -> None:
    rng = np.random.default_rng(1)
    rewards, values, last = rng.normal(size=7), rng.normal(size=7), 0.7
    adv, ret = gae(rewards, values, last, terminated, 0.95, 1.0)
    mc = _discounted_returns(rewards, 0.0 if terminated else last, 0.95)
    np.testing.assert_allclose(adv, mc - values, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(ret, mc, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("terminated", [True, False])
def test_lambda_zero_is_td_error(terminated: bool) -> None:
    rng = np.random.default_rng(2)
    rewards, values, last = rng.normal(size=6), rng.normal(size=6), -1.3
    adv, ret = gae(rewards, values, last, terminated, 0.9, 0.0)
    next_values = np.append(values[1:], 0.0 if terminated else last)
    np.testing.assert_allclose(adv, rewards + 0.9 * next_values - values, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(ret, rewards + 0.9 * next_values, rtol=1e-5, atol=1e-6)


def test_single_step() -> None:
    adv, ret = gae(np.array([2.0]), np.array([0.5]), 4.0, False, 0.5, 0.9)
    np.testing.assert_allclose(adv, [2.0 + 0.5 * 4.0 - 0.5])
    np.testing.assert_allclose(ret, [4.0])
