"""RockSample as a gymnasium VectorEnv: every board in one `VectorRockSample`, numpy throughout.

It behaves as `SyncVectorEnv` of `RockSampleEnv` with same-step autoreset (a board that ends is
reset at once; its last observation is `infos["final_obs"][i]`), but steps all boards in a few
array operations instead of one Python environment per board.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from pogrl.actor.tasks.rocksample.env import RockSampleEnv
from pogrl.actor.tasks.rocksample.layout import RockSampleLayout
from pogrl.actor.tasks.rocksample.vector import VectorRockSample


class RockSampleVectorEnv(gym.vector.VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    metadata = {"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP}  # noqa: RUF012 (gymnasium's convention)

    def __init__(self, layout: RockSampleLayout, max_steps: int, num_envs: int) -> None:
        single = RockSampleEnv(layout, max_steps)
        self.num_envs = num_envs
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = gym.vector.utils.batch_space(single.observation_space, num_envs)
        self.action_space = gym.vector.utils.batch_space(single.action_space, num_envs)
        self._boards = VectorRockSample(layout, num_boards=num_envs, max_steps=max_steps)
        self._rng = np.random.default_rng()

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """`seed`: one int, or one per board (as SyncVectorEnv takes them) that together seed the
        single random stream of all boards."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        return self._boards.reset(self._rng), {}

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        obs, rewards, terminated, truncated = self._boards.step(np.asarray(actions), self._rng)
        done = terminated | truncated
        infos: dict[str, Any] = {}
        if done.any():
            final = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done).tolist():
                final[i] = obs[i]
            infos = {"final_obs": final, "_final_obs": done.copy()}
            obs = self._boards.reset(self._rng, which=done)
        return obs, rewards.astype(np.float64), terminated, truncated, infos
