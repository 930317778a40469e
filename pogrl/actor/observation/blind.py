"""BlindRegion: inside a region of the state space the partial view is frozen and flagged."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pogrl.actor.observation.base import Stage, check_dims

OUTSIDE, INSIDE = 1.0, -1.0  # values of the appended flag dimension


@dataclass(frozen=True)
class Band:
    """The region `low < full[dim] < high` (strict), tested on the full observation."""

    dim: int
    low: float
    high: float

    def __post_init__(self) -> None:
        if not self.low < self.high:
            raise ValueError(f"band needs low < high, got {self.low} and {self.high}")

    def __call__(self, full: np.ndarray) -> bool:
        return bool(self.low < full[self.dim] < self.high)


class BlindRegion(Stage):
    """While `region(full)` holds, the partial view repeats the last partial view seen outside it.

    Both views get one extra last dimension: the full view's is always +1, the partial view's is
    -1 inside the region and +1 outside. An episode that starts inside the region is frozen at its
    first observation.
    """

    def __init__(self, region: Callable[[np.ndarray], bool], dim: int | None = None) -> None:
        self.region = region
        self._dim = dim  # the region's dimension when known, for size checks
        self._held: np.ndarray | None = None

    def __repr__(self) -> str:
        return f"BlindRegion({self.region!r})"

    def view_dim(self, obs_dim: int) -> int:
        dim = getattr(self.region, "dim", self._dim)
        check_dims(None if dim is None else (dim,), obs_dim, "blind region")
        return obs_dim + 1

    def transform(
        self, full: np.ndarray, partial: np.ndarray, rng: np.random.Generator, first: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        inside = self.region(full)
        if first or not inside or self._held is None:
            self._held = partial.copy()
        shown = self._held if inside else partial
        n = len(full)
        full_out, partial_out = np.empty(n + 1, np.float32), np.empty(n + 1, np.float32)
        full_out[:n], full_out[n] = full, OUTSIDE
        partial_out[:n], partial_out[n] = shown, INSIDE if inside else OUTSIDE
        return full_out, partial_out
