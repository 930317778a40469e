"""PPO as an on-policy algorithm for the shared loop."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torch

from pogrl.learner.normalizer import InputStatistics
from pogrl.learner.ppo.config import PPOConfig
from pogrl.learner.ppo.learning import ppo_update
from pogrl.learner.ppo.networks import ActorCritic
from pogrl.learner.rollout import RolloutBatch
from pogrl.policy.history import HistoryLayout


class PPO:
    """With `obs_norm` the input statistics merge each batch after its update: the batch is trained on
    with the statistics its actors acted with (its log-probabilities stay those of the policy being
    updated), and the next batch is collected with the merged ones, as behind SB3's VecNormalize."""

    def __init__(self, layout: HistoryLayout, config: PPOConfig) -> None:
        self.config = config
        self.model = ActorCritic(layout, config)
        self.policy = self.model.policy
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=config.lr, eps=1e-5, fused=True)
        self.input_stats = InputStatistics(layout.input_dim) if config.obs_norm else None
        self.batch_steps = config.batch_steps
        self.gamma = config.gamma
        self.gae_lambda = config.gae_lambda
        self.critic_view = config.critic_view
        self.grad_hook: Callable[[torch.optim.Optimizer], None] | None = None  # between backward and step

    def values(self, inputs: torch.Tensor) -> torch.Tensor:
        return self.model.value(inputs if self.input_stats is None else self.input_stats.value_inputs(inputs))

    def update(self, batch: RolloutBatch, generator: torch.Generator) -> dict[str, float]:
        if self.input_stats is None:
            return ppo_update(self.model, self.optimizer, batch, self.config, generator, self.grad_hook)
        value_inputs = self.input_stats.value_inputs(batch.value_inputs)
        standardised = RolloutBatch(**{**batch._asdict(), "critic_inputs": value_inputs})
        info = ppo_update(self.model, self.optimizer, standardised, self.config, generator,
                          self.grad_hook)
        self.input_stats.update(batch.inputs, batch.value_inputs, self.policy)
        return info

    def state_dict(self) -> dict[str, Any]:
        stats = {} if self.input_stats is None else self.input_stats.state_dict()
        return {"model": self.model.state_dict(), "optimizer": self.optimizer.state_dict(), **stats}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.model.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])
        if self.input_stats is not None:
            self.input_stats.load_state_dict(state)
