"""Stateless stages make many environments' views in one call, equal to one call per environment."""

import numpy as np
import pytest

from pogrl.actor.observation import Band, BlindRegion, Compose, GaussianNoise, Mask, RandomFreeze
from pogrl.actor.observation.base import is_stateless, views_of_rows


@pytest.mark.parametrize("model", [Mask((1, 3)), Compose([Mask((0,)), Mask((2,))]), Compose([])])
def test_rows_equal_per_environment_views(model: Mask | Compose) -> None:
    obs = np.random.default_rng(0).normal(size=(5, 4))
    full, partial = views_of_rows(model, obs, np.random.default_rng(1))
    assert full.dtype == partial.dtype == np.float32
    for i, row in enumerate(obs):
        one_full, one_partial = model.step(row, np.random.default_rng(1))
        np.testing.assert_array_equal(full[i], one_full)
        np.testing.assert_array_equal(partial[i], one_partial)


def test_rows_leave_the_observations_alone() -> None:
    obs = np.ones((3, 2), np.float32)
    views_of_rows(Mask((0,)), obs, np.random.default_rng(0))
    assert (obs == 1.0).all()


def test_noise_rows_have_the_noise_of_the_stage() -> None:
    obs = np.zeros((20_000, 2))
    full, partial = views_of_rows(Compose([GaussianNoise(0.5, dims=(1,))]), obs, np.random.default_rng(0))
    assert (full == 0).all()
    assert (partial[:, 0] == 0).all()
    assert abs(partial[:, 1].std() - 0.5) < 0.01


def test_only_stages_without_episode_state_are_stateless() -> None:
    assert is_stateless(Mask((0,)))
    assert is_stateless(GaussianNoise(1.0))
    assert is_stateless(Compose([Mask((0,)), GaussianNoise(1.0)]))
    assert not is_stateless(BlindRegion(Band(0, 0.0, 1.0)))
    assert not is_stateless(RandomFreeze(0.1, 3))
    assert not is_stateless(Compose([Mask((0,)), RandomFreeze(0.1, 3)]))
    assert not is_stateless(object())
    with pytest.raises(TypeError, match="per-episode state"):
        BlindRegion(Band(0, 0.0, 1.0)).transform_rows(np.zeros((1, 2)), np.zeros((1, 2)), np.random.default_rng(0))
