"""The robot interface: what the robot actor, and test-time evaluation, need from a robot."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import gymnasium as gym
import numpy as np


@dataclass(frozen=True)
class RobotStep:
    """One observation of the robot, and the outcome of the action that led to it."""

    full: np.ndarray | None  # the full (privileged) observation; None where the robot cannot measure it
    partial: np.ndarray  # the partial view, the one a deployed policy acts on
    reward: float = 0.0  # reward of the action that led here (0 after a reset)
    terminated: bool = False  # a terminal state (no bootstrap)
    truncated: bool = False  # the episode was cut (time limit)
    success: bool = False  # the step ended the episode in success, where the task defines success

    @property
    def done(self) -> bool:
        return self.terminated or self.truncated


class RobotDriver(Protocol):
    """One robot (or a stand-in). `step` blocks for as long as the robot takes to carry the action out;
    the robot actor calls it once per control period, `1 / control_hz` seconds apart."""

    control_hz: float  # the rate the robot is meant to be driven at
    observation_dim: int  # entries of `full` and `partial`
    action_space: gym.spaces.Space  # Discrete or Box; `step` clips Box actions to it

    def reset(self, seed: int | None = None) -> RobotStep: ...

    def step(self, action: np.ndarray) -> RobotStep: ...

    def close(self) -> None: ...
