"""TRPO as an on-policy algorithm for the shared loop."""

from __future__ import annotations

import time
from typing import Any

import torch

from pogrl.actor.history import HistoryLayout
from pogrl.learner.rollout import RolloutBatch
from pogrl.learner.trpo.config import TRPOConfig
from pogrl.learner.trpo.learning import trpo_policy_step
from pogrl.learner.trust_region import FlatPolicy, fit_value
from pogrl.learner.trust_region.networks import PolicyAndValue


class TRPO:
    def __init__(self, layout: HistoryLayout, config: TRPOConfig) -> None:
        self.config = config
        self.model = PolicyAndValue(layout, config.hidden, config.activation)
        self.policy = self.model.policy
        self.value = self.model.value
        self.flat = FlatPolicy(self.policy)
        self.value_optimizer = torch.optim.Adam(self.value.parameters(), lr=config.vf_lr)
        self.batch_steps = config.batch_steps
        self.gamma = config.gamma
        self.gae_lambda = config.gae_lambda
        self.rejected_steps = 0

    def values(self, inputs: torch.Tensor) -> torch.Tensor:
        return self.value(inputs)

    def update(self, batch: RolloutBatch, generator: torch.Generator) -> dict[str, float]:
        info = trpo_policy_step(self.flat, batch, self.config)
        self.rejected_steps += int(info["trust/rejected"])
        started = time.perf_counter()
        info["loss/value"] = fit_value(self.value, self.value_optimizer, batch.inputs, batch.returns,
                                       self.config.vf_iters, self.config.vf_minibatch, generator)
        info["time/value_s"] = time.perf_counter() - started
        info["trust/rejected_total"] = float(self.rejected_steps)
        return info

    def state_dict(self) -> dict[str, Any]:
        return {"model": self.model.state_dict(), "value_optimizer": self.value_optimizer.state_dict(),
                "rejected_steps": self.rejected_steps}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.model.load_state_dict(state["model"])
        self.value_optimizer.load_state_dict(state["value_optimizer"])
        self.rejected_steps = int(state["rejected_steps"])
