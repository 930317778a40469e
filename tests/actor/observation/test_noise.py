import numpy as np
import pytest

from pogrl.actor.observation import GaussianNoise


def test_noise_has_the_stated_mean_and_sigma_on_every_dim() -> None:
    model, rng = GaussianNoise(0.3), np.random.default_rng(1)
    obs = np.array([1.0, -2.0, 0.5, 10.0])
    diffs = []
    for _ in range(20_000):
        full, partial = model.step(obs, rng)
        np.testing.assert_array_equal(full, obs.astype(np.float32))
        diffs.append(partial - full)
    noise = np.array(diffs)
    # 20k samples per dim: s.e. of the mean 0.0021, of the sd 0.0015; tolerance 0.01 (> 4.5 s.e.)
    np.testing.assert_allclose(noise.mean(axis=0), 0.0, atol=0.01)
    np.testing.assert_allclose(noise.std(axis=0), 0.3, atol=0.01)
    assert abs(np.corrcoef(noise.T)[0, 1]) < 0.03  # dims are independent


def test_noise_on_chosen_dims_only() -> None:
    _full, partial = GaussianNoise(1.0, (2,)).reset(np.zeros(4), np.random.default_rng(0))
    assert partial[2] != 0.0
    np.testing.assert_array_equal(np.delete(partial, 2), 0.0)


def test_noise_is_reproducible_from_the_generator() -> None:
    first = GaussianNoise(0.3).reset(np.zeros(3), np.random.default_rng(7))[1]
    second = GaussianNoise(0.3).reset(np.zeros(3), np.random.default_rng(7))[1]
    np.testing.assert_array_equal(first, second)


def test_noise_needs_a_positive_sigma() -> None:
    with pytest.raises(ValueError, match="sigma"):
        GaussianNoise(0.0)
