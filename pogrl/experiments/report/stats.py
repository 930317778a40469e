"""The paper's statistics: mean over seeds ± standard error; bootstrapped 95% bands for curves."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MeanSE:
    mean: float | None  # None when there is no value at all
    se: float | None  # standard error of the mean; None with fewer than two values
    n: int

    def format(self, digits: int = 2) -> str:
        if self.mean is None:
            return "-"
        if self.se is None:
            return f"{self.mean:.{digits}f}"
        return f"{self.mean:.{digits}f} ± {self.se:.{digits}f}"


def mean_se(values: Sequence[float]) -> MeanSE:
    """Mean and standard error (sample standard deviation, ddof 1, over sqrt(n)); non-finite values dropped."""
    data = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=np.float64)
    n = len(data)
    if n == 0:
        return MeanSE(None, None, 0)
    mean = float(data.mean())
    se = float(data.std(ddof=1) / math.sqrt(n)) if n > 1 else None
    return MeanSE(mean, se, n)


def bootstrap_ci(
    samples: np.ndarray, level: float = 0.95, n_boot: int = 2000, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Percentile bootstrap band of the mean over axis 0 (seeds) at every point of axis 1.

    `samples` is [n_seeds, n_points] (a 1-D array is one point). Seeds are resampled with
    replacement, the same draw for every point, so a band is the band of a mean curve.
    """
    data = np.asarray(samples, dtype=np.float64)
    if data.ndim == 1:
        data = data[:, None]
    n = data.shape[0]
    if n == 0:
        raise ValueError("no samples")
    if not 0 < level < 1:
        raise ValueError("level must be in (0, 1)")
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, n, size=(n_boot, n))
    means = data[draws].mean(axis=1)  # [n_boot, n_points]
    tail = (1 - level) / 2 * 100
    low, high = np.percentile(means, [tail, 100 - tail], axis=0)
    return low, high


@dataclass(frozen=True)
class Curve:
    x: np.ndarray  # global samples
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    n: int  # seeds


def mean_curve(runs: Sequence[tuple[np.ndarray, np.ndarray]], points: int = 100, level: float = 0.95) -> Curve | None:
    """Seeds' (samples, value) curves on a common x grid (up to the shortest run), mean and bootstrap band.

    Each run is interpolated linearly between its own points; none is extrapolated past its end.
    """
    usable = [(np.asarray(x, float), np.asarray(y, float)) for x, y in runs]
    usable = [(x[np.isfinite(y)], y[np.isfinite(y)]) for x, y in usable]
    usable = [(x, y) for x, y in usable if len(x) > 0]
    if not usable:
        return None
    start = max(float(x[0]) for x, _ in usable)
    stop = min(float(x[-1]) for x, _ in usable)
    if stop < start:
        return None
    grid = np.linspace(start, stop, points) if stop > start else np.array([start])
    values = np.stack([np.interp(grid, x, y) for x, y in usable])
    low, high = bootstrap_ci(values, level=level)
    return Curve(grid, values.mean(axis=0), low, high, len(usable))
