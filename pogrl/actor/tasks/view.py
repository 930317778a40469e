"""ObservationView: a gymnasium wrapper that shows one view (full or partial) of an observation model."""

from __future__ import annotations

from typing import Any, Literal, SupportsFloat

import gymnasium as gym
import numpy as np

from pogrl.actor.observation import ObservationModel

View = Literal["full", "partial"]
_MODEL_SEED_SALT = 0x0B5E  # the model's noise stream differs from the environment's for one seed


class ObservationView(gym.Wrapper[np.ndarray, Any, np.ndarray, Any]):
    """Feeds every observation through `model` and returns its `view`; reward and termination
    are the environment's own. `reset(seed=s)` also seeds the model's random numbers."""

    def __init__(self, env: gym.Env[np.ndarray, Any], model: ObservationModel, view: View = "partial") -> None:
        super().__init__(env)
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise ValueError(f"observation models need a 1-D Box observation space, got {space}")
        if view not in ("full", "partial"):
            raise ValueError(f"view must be 'full' or 'partial', got {view!r}")
        self.model, self.view = model, view
        self._partial = view == "partial"
        dim = model.view_dim(space.shape[0])
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (dim,), np.float32)
        self._rng = np.random.default_rng()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        if seed is not None:
            self._rng = np.random.default_rng([seed, _MODEL_SEED_SALT])
        full, partial = self.model.reset(obs, self._rng)
        return (partial if self._partial else full), info

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        full, partial = self.model.step(obs, self._rng)
        return (partial if self._partial else full), reward, terminated, truncated, info
