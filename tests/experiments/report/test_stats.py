"""The paper's statistics on inputs worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pogrl.experiments.report import bootstrap_ci, mean_curve, mean_se


def test_mean_and_standard_error_by_hand() -> None:
    # values 1, 2, 3, 6: mean 3; deviations -2, -1, 0, 3; sum of squares 14; s^2 = 14/3; se = sqrt(14/3)/2
    stat = mean_se([1.0, 2.0, 3.0, 6.0])
    assert stat.mean == pytest.approx(3.0)
    assert stat.se == pytest.approx(math.sqrt(14 / 3) / 2)
    assert stat.n == 4
    assert stat.format() == "3.00 ± 1.08"


def test_one_value_has_no_standard_error_and_none_has_no_mean() -> None:
    assert mean_se([5.0]).se is None
    assert mean_se([5.0]).format() == "5.00"
    empty = mean_se([])
    assert (empty.mean, empty.se, empty.n, empty.format()) == (None, None, 0, "-")
    assert mean_se([1.0, float("nan"), 3.0]).n == 2


def test_bootstrap_band_contains_the_mean_and_shrinks_with_more_seeds() -> None:
    rng = np.random.default_rng(1)
    widths = []
    for n in (5, 20, 80):
        samples = rng.normal(10.0, 2.0, size=(n, 3))
        low, high = bootstrap_ci(samples)
        mean = samples.mean(axis=0)
        assert np.all(low <= mean)
        assert np.all(mean <= high)
        widths.append(float(np.mean(high - low)))
    assert widths[0] > widths[1] > widths[2]
    # about 2 * 1.96 * sigma / sqrt(n) for n = 80
    assert widths[2] == pytest.approx(2 * 1.96 * 2.0 / math.sqrt(80), rel=0.35)


def test_bootstrap_of_identical_seeds_is_a_point() -> None:
    low, high = bootstrap_ci(np.full((4, 2), 7.0))
    assert np.allclose(low, 7.0)
    assert np.allclose(high, 7.0)
    with pytest.raises(ValueError, match="no samples"):
        bootstrap_ci(np.empty((0, 3)))


def test_mean_curve_interpolates_on_the_shortest_run() -> None:
    runs = [(np.array([0.0, 10.0, 20.0]), np.array([0.0, 10.0, 20.0])),
            (np.array([0.0, 15.0]), np.array([2.0, 17.0]))]
    curve = mean_curve(runs, points=4)
    assert curve is not None
    assert curve.n == 2
    assert curve.x[-1] == 15.0
    assert np.allclose(curve.mean, curve.x + 1.0)  # y = x and y = x + 2
    assert np.all(curve.low <= curve.mean)
    assert np.all(curve.mean <= curve.high)
    assert mean_curve([(np.array([]), np.array([]))]) is None
