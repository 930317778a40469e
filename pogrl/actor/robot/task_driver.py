"""TaskDriver: a task's environment and observation model behind the robot interface."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from pogrl.actor.observation import ObservationModel
from pogrl.actor.robot.driver import RobotStep
from pogrl.actor.tasks import Task

_MODEL_SEED_SALT = 0x0B5E


class TaskDriver:
    """Steps `task`'s environment as fast as asked; `control_hz` only tells the robot actor the rate."""

    def __init__(self, task: Task, control_hz: float = 50.0, full_observation: bool = True) -> None:
        self.task = task
        self.control_hz = control_hz
        self.full_observation = full_observation  # False: behave like a robot that measures the partial view only
        self.env: gym.Env[Any, Any] = task.make_env()
        self.model: ObservationModel = task.make_observation_model()
        space = self.env.observation_space
        self.observation_dim = self.model.view_dim(int(np.prod(space.shape or (1,))))
        self.action_space = self.env.action_space
        self._rng = np.random.default_rng()

    def _clip(self, action: np.ndarray) -> Any:
        if isinstance(self.action_space, gym.spaces.Box):
            return np.clip(np.asarray(action, dtype=np.float32).reshape(self.action_space.shape),
                           self.action_space.low, self.action_space.high)
        return int(np.asarray(action).reshape(()))

    def _full(self, full: np.ndarray) -> np.ndarray | None:
        return full if self.full_observation else None

    def reset(self, seed: int | None = None) -> RobotStep:
        obs, _ = self.env.reset(seed=seed)
        if seed is not None:
            self._rng = np.random.default_rng([seed, _MODEL_SEED_SALT])
        full, partial = self.model.reset(np.asarray(obs).ravel(), self._rng)
        return RobotStep(self._full(full), partial)

    def step(self, action: np.ndarray) -> RobotStep:
        obs, reward, terminated, truncated, info = self.env.step(self._clip(action))
        full, partial = self.model.step(np.asarray(obs).ravel(), self._rng)
        key = self.task.success_key
        success = bool(key is not None and info.get(key, False))
        return RobotStep(self._full(full), partial, float(reward), bool(terminated), bool(truncated), success)

    def close(self) -> None:
        self.env.close()
