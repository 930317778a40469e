"""What a task is: an environment that yields full observations, and the model of its partial view."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import gymnasium as gym

from pogrl.actor.observation import ObservationModel


@dataclass(frozen=True)
class Task:
    task_id: str  # the id given to `pogrl train --task`
    make_env: Callable[[], gym.Env]  # an environment whose observations are the full state
    make_observation_model: Callable[[], ObservationModel]  # one per environment instance
    discount: float | None = None  # the task's own discount for reporting (None: undiscounted)
    baselines: tuple[tuple[str, float], ...] = ()  # named reference returns, e.g. ("exit-only", 8.57)
    success_key: str | None = None  # an info key that is true at the step an episode succeeds (None: no success)
    observation_names: tuple[str, ...] = ()  # one name per full-observation entry, when the task names them
    # n environments stepped together in one VectorEnv (same-step autoreset); None: SyncVectorEnv of make_env
    make_vector_env: Callable[[int], gym.vector.VectorEnv] | None = None
