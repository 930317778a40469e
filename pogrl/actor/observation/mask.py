"""Mask: the partial view has some dimensions overwritten with zeros."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from pogrl.actor.observation.base import Stage, check_dims, dims_index


def parse_dims(text: str) -> tuple[int, ...]:
    """'1,3' or '2-6' or '1,4-6' to sorted unique 0-based indices."""
    dims: set[int] = set()
    for part in text.replace(" ", "").split(","):
        if not part:
            continue
        low, sep, high = part.partition("-")
        if not low.isdigit() or (sep and not high.isdigit()):
            raise ValueError(f"cannot read dimension range {part!r} (expected N or N-M, 0-based)")
        first, last = int(low), int(high) if sep else int(low)
        if last < first:
            raise ValueError(f"dimension range {part!r} ends before it starts")
        dims.update(range(first, last + 1))
    return tuple(sorted(dims))


@dataclass(frozen=True)
class Mask(Stage):
    dims: tuple[int, ...]
    _index: np.ndarray = field(init=False, repr=False, compare=False)
    stateless: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "dims", tuple(sorted(set(self.dims))))
        object.__setattr__(self, "_index", dims_index(self.dims))

    def view_dim(self, obs_dim: int) -> int:
        check_dims(self.dims, obs_dim, "mask")
        return obs_dim

    def transform(
        self, full: np.ndarray, partial: np.ndarray, rng: np.random.Generator, first: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        partial[self._index] = 0.0
        return full, partial

    def transform_rows(
        self, full: np.ndarray, partial: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        partial[:, self._index] = 0.0
        return full, partial
