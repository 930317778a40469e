import numpy as np
import pytest

from pogrl.actor.observation import Mask, parse_dims


def test_parse_dims_reads_lists_and_ranges() -> None:
    assert parse_dims("1,4-6") == (1, 4, 5, 6)
    assert parse_dims("2-3, 0") == (0, 2, 3)


@pytest.mark.parametrize("text", ["a", "3-1", "1-", "-2"])
def test_parse_dims_rejects_bad_ranges(text: str) -> None:
    with pytest.raises(ValueError, match="range"):
        parse_dims(text)


def test_mask_zeroes_only_its_dims_and_keeps_the_full_view() -> None:
    obs = np.arange(1.0, 6.0)
    full, partial = Mask((1, 3)).reset(obs, np.random.default_rng(0))
    np.testing.assert_array_equal(full, [1, 2, 3, 4, 5])
    np.testing.assert_array_equal(partial, [1, 0, 3, 0, 5])
    assert full.dtype == partial.dtype == np.float32
    assert obs[1] == 2.0  # the input is not modified


def test_mask_outside_the_observation_is_an_error() -> None:
    with pytest.raises(ValueError, match="outside an observation of size 4"):
        Mask((4,)).view_dim(4)
    assert Mask((3,)).view_dim(4) == 4
