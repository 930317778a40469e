"""Held-out R^2 of the probe's regressions on inputs with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from pogrl.learner.recoverability import ProbeSettings, fit_predict, held_out, r2_scores, recoverability

FAST = ProbeSettings(epochs=30, hidden=(32, 32), batch_size=64)


def test_r2_is_one_for_a_perfect_fit_zero_for_the_mean_and_nan_for_a_constant() -> None:
    truth = np.array([[1.0, 2.0, 5.0], [2.0, 4.0, 5.0], [3.0, 9.0, 5.0]])
    predicted = np.array([[1.0, 5.0, 5.0], [2.0, 5.0, 5.0], [3.0, 5.0, 5.0]])
    scores = r2_scores(truth, predicted)
    assert scores[0] == pytest.approx(1.0)
    assert scores[1] == pytest.approx(0.0)
    assert np.isnan(scores[2])


def test_r2_is_negative_for_a_fit_worse_than_the_mean() -> None:
    truth = np.array([[0.0], [1.0]])
    assert r2_scores(truth, np.array([[1.0], [0.0]]))[0] == pytest.approx(-3.0)


def test_held_out_takes_whole_episodes() -> None:
    episode = np.array([0, 0, 1, 1, 1, 2, 5, 5])
    np.testing.assert_array_equal(held_out(episode, 5), [True, True, False, False, False, False, True, True])
    with pytest.raises(ValueError, match="held-out"):
        held_out(np.array([1, 2, 3]), 5)
    with pytest.raises(ValueError, match="at least 2"):
        held_out(episode, 1)


def _rows(n: int = 2000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 3)), np.arange(n) // 10


def test_linear_recovers_a_linear_target_and_nothing_of_independent_noise() -> None:
    x, episode = _rows()
    noise = np.random.default_rng(1).normal(size=len(x))
    targets = np.stack([3.0 * x[:, 0] - 2.0 * x[:, 2] + 7.0, noise], axis=1)
    scores = recoverability({"x": x}, targets, episode, FAST)["x"]
    assert scores["linear"][0] > 0.999
    assert scores["mlp"][0] > 0.95
    assert abs(scores["linear"][1]) < 0.05
    assert scores["mlp"][1] < 0.1


def test_mlp_recovers_a_nonlinear_target_the_linear_fit_cannot() -> None:
    x, episode = _rows()
    targets = (x[:, :1] ** 2) * 4.0
    scores = recoverability({"x": x}, targets, episode, FAST)["x"]
    assert scores["mlp"][0] > 0.9
    assert scores["linear"][0] < 0.1


def test_scores_come_per_named_input() -> None:
    x, episode = _rows()
    targets = x[:, 1:2]
    scores = recoverability({"with": x, "without": x[:, [0, 2]]}, targets, episode, FAST)
    assert scores["with"]["linear"][0] > 0.999
    assert scores["without"]["linear"][0] < 0.05


def test_an_unknown_regressor_is_named() -> None:
    x, _ = _rows(20)
    with pytest.raises(ValueError, match="unknown regressor 'tree'"):
        fit_predict("tree", x, x, x, FAST)


def test_validation_rows_stop_the_mlp_before_it_memorises_noise() -> None:
    rng = np.random.default_rng(0)
    x, y = rng.normal(size=(300, 20)), rng.normal(size=(300, 1))
    train = np.arange(300) < 200
    settings = ProbeSettings(epochs=150, hidden=(64,), batch_size=32)
    memorised = r2_scores(y[~train], fit_predict("mlp", x[train], y[train], x[~train], settings))[0]
    stopped = r2_scores(y[~train], fit_predict("mlp", x[train], y[train], x[~train], settings,
                                               validation=np.arange(200) >= 150))[0]
    assert memorised < -0.3
    assert stopped > -0.15
