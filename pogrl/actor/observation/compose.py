"""Compose: apply observation stages in order to the (full view, partial view) pair."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from pogrl.actor.observation.base import Stage


class Compose(Stage):
    """Stages applied left to right; each stage's dimensions index its own input view."""

    def __init__(self, stages: Iterable[Stage]) -> None:
        self.stages = tuple(stages)

    def __repr__(self) -> str:
        return f"Compose({list(self.stages)!r})"

    @property
    def stateless(self) -> bool:  # type: ignore[override]
        return all(stage.stateless for stage in self.stages)

    def view_dim(self, obs_dim: int) -> int:
        for stage in self.stages:
            obs_dim = stage.view_dim(obs_dim)
        return obs_dim

    def transform(
        self, full: np.ndarray, partial: np.ndarray, rng: np.random.Generator, first: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        for stage in self.stages:
            full, partial = stage.transform(full, partial, rng, first)
        return full, partial

    def transform_rows(
        self, full: np.ndarray, partial: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        for stage in self.stages:
            full, partial = stage.transform_rows(full, partial, rng)
        return full, partial
