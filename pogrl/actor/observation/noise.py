"""GaussianNoise: the partial view has zero-mean Gaussian noise added to some dimensions."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from pogrl.actor.observation.base import Stage, check_dims, dims_index


@dataclass(frozen=True)
class GaussianNoise(Stage):
    sigma: float
    dims: tuple[int, ...] | None = None  # None: every dimension
    _index: slice | np.ndarray = field(init=False, repr=False, compare=False)
    stateless: ClassVar[bool] = True

    def __post_init__(self) -> None:
        if not self.sigma > 0:
            raise ValueError(f"noise sigma must be positive, got {self.sigma}")
        if self.dims is not None:
            object.__setattr__(self, "dims", tuple(sorted(set(self.dims))))
        object.__setattr__(self, "_index", dims_index(self.dims))

    def view_dim(self, obs_dim: int) -> int:
        check_dims(self.dims, obs_dim, "noise")
        return obs_dim

    def transform(
        self, full: np.ndarray, partial: np.ndarray, rng: np.random.Generator, first: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        count = len(partial) if self.dims is None else len(self.dims)
        partial[self._index] += rng.normal(0.0, self.sigma, count).astype(np.float32)
        return full, partial

    def transform_rows(
        self, full: np.ndarray, partial: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        count = partial.shape[1] if self.dims is None else len(self.dims)
        partial[:, self._index] += rng.normal(0.0, self.sigma, (len(partial), count)).astype(np.float32)
        return full, partial
