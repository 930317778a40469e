"""Policy lag of the samples an update trains on, in policy versions and in updates.

A sample acted by policy version v, trained on when the learner has done `u` updates and published
version V, is `V - v` versions and `u - published(v)` updates old, where `published(v)` is the update
count at which version v was published. Off-policy, that is the replay's age plus the acting delay.
On-policy learners record the versions only: one of their iterations is one update, so the lag in
updates is the lag in versions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

LAG_KEYS = ("lag/updates_mean", "lag/updates_max", "lag/versions_mean", "lag/versions_max")


def version_lag_metrics(lags: np.ndarray) -> dict[str, float | None]:
    """Mean and maximum of samples' lags in versions (on-policy: the batch trained on); None for no samples."""
    if len(lags) == 0:
        return {"lag/versions_mean": None, "lag/versions_max": None}
    return {"lag/versions_mean": float(lags.mean()), "lag/versions_max": float(lags.max())}


@dataclass
class PolicyLag:
    """Accumulates the lag of every batch of an iteration; `metrics` reads and restarts it.

    `published` maps a version to the update count it was published at; a version it does not know
    (from before a resume) is taken as published at `version * iteration_updates`, the cadence's count.
    """

    iteration_updates: int
    published: dict[int, int] = field(default_factory=lambda: {0: 0})
    _count: int = 0
    _sums: np.ndarray = field(default_factory=lambda: np.zeros(2))
    _maxima: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def publish(self, version: int, updates: int) -> None:
        self.published[version] = updates

    def published_at(self, versions: np.ndarray) -> np.ndarray:
        """The update count at which each of `versions` was published."""
        unique, inverse = np.unique(versions, return_inverse=True)
        counts = [self.published.get(int(v), int(v) * self.iteration_updates) for v in unique]
        return np.asarray(counts, np.int64)[inverse.reshape(-1)]

    def observe(self, versions: np.ndarray, version_now: int, updates_now: int) -> None:
        """Add a batch of samples acted by `versions`, trained on at `version_now` after `updates_now` updates."""
        if len(versions) == 0:
            return
        by_version = np.maximum(version_now - versions, 0)
        by_updates = np.maximum(updates_now - self.published_at(versions), 0)
        self._count += len(versions)
        self._sums += (by_updates.sum(), by_version.sum())
        self._maxima = np.maximum(self._maxima, (by_updates.max(), by_version.max()))

    def metrics(self) -> dict[str, float | None]:
        """The iteration's mean and maximum lags (None before any batch), and a fresh start."""
        if self._count == 0:
            return dict.fromkeys(LAG_KEYS)
        means = self._sums / self._count
        result: dict[str, float | None] = {
            "lag/updates_mean": float(means[0]), "lag/updates_max": float(self._maxima[0]),
            "lag/versions_mean": float(means[1]), "lag/versions_max": float(self._maxima[1])}
        self._count, self._sums, self._maxima = 0, np.zeros(2), np.zeros(2)
        return result
