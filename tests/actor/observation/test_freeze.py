import numpy as np
import pytest

from pogrl.actor.observation import RandomFreeze


def partial_views(model: RandomFreeze, steps: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    rows = [model.reset(np.array([0.0, 100.0]), rng)[1]]
    rows += [model.step(np.array([float(t), 100.0 + t]), rng)[1] for t in range(1, steps)]
    return np.array(rows)


def test_a_freeze_holds_the_previous_value_for_exactly_k_frames() -> None:
    views = partial_views(RandomFreeze(0.2, 3, dims=(0,)), 2000)
    np.testing.assert_array_equal(views[:, 1], 100.0 + np.arange(2000))  # dim 1 is never frozen
    stale = views[:, 0] != np.arange(2000)
    assert not stale[0]
    starts = np.flatnonzero(stale[1:] & ~stale[:-1]) + 1
    assert len(starts) > 100
    for t in starts:
        end = t + 3
        if end + 1 < len(views):
            np.testing.assert_array_equal(views[t:end, 0], t - 1)  # the value shown before the freeze
            assert not stale[t - 1]
            assert not stale[end]


def test_frozen_share_matches_the_renewal_rate() -> None:
    # Cycles of 1/p fresh frames on average, then k frozen: share p*k / (p*k + 1) = 0.2 for p = 0.05, k = 5.
    views = partial_views(RandomFreeze(0.05, 5), 60_000, seed=3)
    stale = (views[:, 0] != np.arange(60_000)).mean()
    assert stale == pytest.approx(0.2, abs=0.01)  # about 2400 cycles: s.e. about 0.003


def test_p_zero_never_freezes_and_p_one_always_freezes_after_the_first_step() -> None:
    assert (partial_views(RandomFreeze(0.0, 5), 50)[:, 0] == np.arange(50)).all()
    views = partial_views(RandomFreeze(1.0, 4), 9)
    np.testing.assert_array_equal(views[:, 0], [0, 0, 0, 0, 0, 5, 5, 5, 5])


@pytest.mark.parametrize(("p", "frames"), [(-0.1, 2), (1.5, 2), (0.5, 0)])
def test_bad_settings_are_rejected(p: float, frames: int) -> None:
    with pytest.raises(ValueError, match="freeze"):
        RandomFreeze(p, frames)
