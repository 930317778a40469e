import numpy as np

from pogrl.actor.observation import Band, BlindRegion, Compose, GaussianNoise, Mask


def test_stages_apply_in_order_and_each_indexes_its_own_input() -> None:
    model = Compose([Mask((0,)), BlindRegion(Band(1, 0.0, 1.0)), Mask((2,))])
    assert model.view_dim(2) == 3
    full, partial = model.reset(np.array([5.0, 2.0]), np.random.default_rng(0))
    np.testing.assert_array_equal(full, [5, 2, 1])
    np.testing.assert_array_equal(partial, [0, 2, 0])  # the second mask hides the flag


def test_noise_then_mask_leaves_masked_dims_zero() -> None:
    model = Compose([GaussianNoise(1.0), Mask((1,))])
    _, partial = model.step(np.ones(3), np.random.default_rng(0))
    assert partial[1] == 0.0
    assert partial[0] != 1.0


def test_empty_compose_is_the_identity() -> None:
    full, partial = Compose([]).reset(np.arange(3.0), np.random.default_rng(0))
    np.testing.assert_array_equal(full, partial)
