import numpy as np
import pytest

from pogrl.actor.observation import Band, BlindRegion


def run(model: BlindRegion, ys: list[float]) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    views = [model.reset(np.array([0.0, ys[0]]), rng)]
    views += [model.step(np.array([float(i), y]), rng) for i, y in enumerate(ys[1:], start=1)]
    return np.array([f for f, _ in views]), np.array([p for _, p in views])


def test_inside_the_band_the_partial_view_is_frozen_at_the_last_outside_value() -> None:
    full, partial = run(BlindRegion(Band(1, 0.4, 0.6)), [0.9, 0.7, 0.5, 0.45, 0.3, 0.55, 0.2])
    np.testing.assert_array_equal(full[:, 2], 1.0)  # the full view's flag is always +1
    np.testing.assert_allclose(full[:, :2], np.c_[np.arange(7.0), [0.9, 0.7, 0.5, 0.45, 0.3, 0.55, 0.2]])
    np.testing.assert_array_equal(partial[:, 2], [1, 1, -1, -1, 1, -1, 1])
    np.testing.assert_allclose(partial[2], [1.0, 0.7, -1.0])  # step 1's value, held
    np.testing.assert_allclose(partial[3], [1.0, 0.7, -1.0])
    np.testing.assert_allclose(partial[4], [4.0, 0.3, 1.0])
    np.testing.assert_allclose(partial[5], [4.0, 0.3, -1.0])


def test_band_edges_are_outside() -> None:
    band = Band(0, 0.4, 0.6)
    assert not band(np.array([0.4]))
    assert not band(np.array([0.6]))
    assert band(np.array([0.5]))


def test_an_episode_starting_inside_is_frozen_at_its_first_value() -> None:
    _, partial = run(BlindRegion(Band(1, 0.0, 1.0)), [0.5, 0.6, 0.7])
    np.testing.assert_allclose(partial, [[0, 0.5, -1], [0, 0.5, -1], [0, 0.5, -1]])


def test_reset_forgets_the_previous_episode() -> None:
    model = BlindRegion(Band(1, 0.4, 0.6))
    run(model, [0.9, 0.5])
    _, partial = run(model, [0.8, 0.5])
    np.testing.assert_allclose(partial[1], [0.0, 0.8, -1.0])


def test_both_views_get_one_flag_dimension() -> None:
    assert BlindRegion(Band(1, 0.0, 1.0)).view_dim(8) == 9
    with pytest.raises(ValueError, match="outside"):
        BlindRegion(Band(8, 0.0, 1.0)).view_dim(8)
