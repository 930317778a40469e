"""The observation-model interface: how a partial view is made from the full observation."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import ClassVar, Protocol

import numpy as np


class ObservationModel(Protocol):
    """Turns one environment's full observations into a (full view, partial view) pair.

    Both views have `view_dim(obs_dim)` entries. A model may keep per-episode state (a frozen
    value, a countdown): `reset` starts an episode, `step` continues it. One instance serves one
    environment.
    """

    def view_dim(self, obs_dim: int) -> int: ...

    def reset(self, full: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]: ...

    def step(self, full: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]: ...


class Stage(ABC):
    """An observation model built as one step of a pipeline over (full view, partial view).

    `transform` receives float32 views it may modify in place (the partial view starts as a copy of
    the full one) and returns the pair it passes on, possibly longer (a flag dimension). `Compose`
    chains stages; used alone a stage is an `ObservationModel`.

    A `stateless` stage (its views depend on nothing but the current observation and the rng) also
    implements `transform_rows`, the same on [n, dim] views of n environments at once; the actor
    then makes every environment's views in one call (`views_of_rows`).
    """

    stateless: ClassVar[bool] = False

    @abstractmethod
    def view_dim(self, obs_dim: int) -> int: ...

    @abstractmethod
    def transform(
        self, full: np.ndarray, partial: np.ndarray, rng: np.random.Generator, first: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        """`first` is True on an episode's first observation (after reset)."""

    def transform_rows(
        self, full: np.ndarray, partial: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """Stateless stages only: `transform` of [n, dim] views (row i: environment i)."""
        raise TypeError(f"{type(self).__name__} keeps per-episode state; use transform per environment")

    def reset(self, full: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        view = np.array(full, dtype=np.float32)
        return self.transform(view, view.copy(), rng, True)

    def step(self, full: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        view = np.array(full, dtype=np.float32)
        return self.transform(view, view.copy(), rng, False)


def check_dims(dims: Sequence[int] | None, obs_dim: int, what: str) -> None:
    """Raise if a stage's dimensions do not fit an observation of size obs_dim (None: all)."""
    if dims and (max(dims) >= obs_dim or min(dims) < 0):
        raise ValueError(f"{what} dimension {max(dims)} is outside an observation of size {obs_dim}")


def dims_index(dims: Sequence[int] | None) -> slice | np.ndarray:
    """An index selecting `dims` (None: every dimension)."""
    return slice(None) if dims is None else np.asarray(dims, dtype=np.intp)


def is_stateless(model: object) -> bool:
    """Whether `model` is a stage whose views can be made for many environments in one call."""
    return isinstance(model, Stage) and model.stateless


def views_of_rows(model: Stage, full: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(full, partial) views [n, view_dim] of [n, obs_dim] observations through a stateless stage."""
    view = np.array(full, dtype=np.float32)
    return model.transform_rows(view, view.copy(), rng)
