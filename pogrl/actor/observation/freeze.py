"""RandomFreeze: the partial view sometimes keeps showing an old value for a few frames."""

from __future__ import annotations

import numpy as np

from pogrl.actor.observation.base import Stage, check_dims, dims_index


class RandomFreeze(Stage):
    """Each step after a fresh one starts a freeze with probability `p`.

    A freeze started at step t shows, in `dims` (None: all), the value shown at step t-1 for
    steps t .. t+frames-1; step t+frames is fresh again, as is an episode's first step. One
    uniform number is drawn per step that follows a fresh step. Share of frozen steps in the
    long run: p * frames / (p * frames + 1).
    """

    def __init__(self, p: float, frames: int, dims: tuple[int, ...] | None = None) -> None:
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"freeze probability must be in [0, 1], got {p}")
        if frames < 1:
            raise ValueError(f"freeze length must be at least 1 frame, got {frames}")
        self.p, self.frames = p, frames
        self.dims = None if dims is None else tuple(sorted(set(dims)))
        self._index = dims_index(self.dims)
        self._held: np.ndarray | None = None
        self._left = 0  # frozen frames still to show
        self._last_fresh = True

    def __repr__(self) -> str:
        return f"RandomFreeze(p={self.p}, frames={self.frames}, dims={self.dims})"

    def view_dim(self, obs_dim: int) -> int:
        check_dims(self.dims, obs_dim, "freeze")
        return obs_dim

    def transform(
        self, full: np.ndarray, partial: np.ndarray, rng: np.random.Generator, first: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        if first or self._held is None:
            frozen, self._left = False, 0
        elif self._left > 0:
            frozen = True
        else:
            frozen = self._last_fresh and rng.random() < self.p
            self._left = self.frames if frozen else 0
        if frozen:
            partial[self._index] = self._held
            self._left -= 1
        else:
            self._held = partial[self._index].copy()
        self._last_fresh = not frozen
        return full, partial
