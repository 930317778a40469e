"""PPO as an on-policy algorithm for the shared loop."""

from __future__ import annotations

from typing import Any

import torch

from pogrl.actor.history import HistoryLayout
from pogrl.learner.ppo.config import PPOConfig
from pogrl.learner.ppo.learning import ppo_update
from pogrl.learner.ppo.networks import ActorCritic
from pogrl.learner.rollout import RolloutBatch


class PPO:
    def __init__(self, layout: HistoryLayout, config: PPOConfig) -> None:
        self.config = config
        self.model = ActorCritic(layout, config)
        self.policy = self.model.policy
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=config.lr, eps=1e-5)
        self.batch_steps = config.batch_steps
        self.gamma = config.gamma
        self.gae_lambda = config.gae_lambda
        self.critic_view = config.critic_view

    def values(self, inputs: torch.Tensor) -> torch.Tensor:
        return self.model.value(inputs)

    def update(self, batch: RolloutBatch, generator: torch.Generator) -> dict[str, float]:
        return ppo_update(self.model, self.optimizer, batch, self.config, generator)

    def state_dict(self) -> dict[str, Any]:
        return {"model": self.model.state_dict(), "optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.model.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])
