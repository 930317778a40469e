"""A toy algorithm that registers itself: REINFORCE with a learned baseline, on-policy.

It lives in the test suite only, to show that an algorithm needs no edit outside its own module:
`plugins: [tests.plugins.toy_reinforce]` in a run config, then `algo: toy-reinforce`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
from torch import nn

from pogrl.learner.registry import AgentContext, AlgorithmBuilder, Constraint, Preset, RunFacts, register
from pogrl.learner.rollout import RolloutBatch
from pogrl.policy.history import HistoryLayout
from pogrl.policy.networks import PolicyNet
from pogrl.proto import PolicySpec


@dataclass(frozen=True)
class ToyConfig:
    batch_steps: int = 256
    """Samples per update."""
    lr: float = 0.01
    """Adam learning rate, policy and baseline."""
    hidden: tuple[int, ...] = (16,)
    """Hidden widths of the policy."""
    gamma: float = 0.99
    gae_lambda: float = 1.0  # 1: Monte-Carlo returns, as REINFORCE

    def __post_init__(self) -> None:
        if self.batch_steps < 1 or self.lr <= 0:
            raise ValueError("batch_steps must be at least 1 and lr positive")


def toy_spec(config: ToyConfig, layout: HistoryLayout) -> PolicySpec:
    return PolicySpec(kind="categorical" if layout.discrete else "gaussian", input_dim=layout.input_dim,
                      action_dim=layout.action_dim, hidden=list(config.hidden), activation="tanh")


class ToyReinforce:
    critic_view = "same"

    def __init__(self, layout: HistoryLayout, config: ToyConfig) -> None:
        self.policy = PolicyNet(toy_spec(config, layout))
        self.baseline = nn.Linear(layout.input_dim, 1)
        self.optimizer = torch.optim.Adam([*self.policy.parameters(), *self.baseline.parameters()], lr=config.lr)
        self.batch_steps, self.gamma, self.gae_lambda = config.batch_steps, config.gamma, config.gae_lambda
        self.updates = 0

    def values(self, inputs: torch.Tensor) -> torch.Tensor:
        return self.baseline(inputs).squeeze(-1)

    def update(self, batch: RolloutBatch, generator: torch.Generator) -> dict[str, float]:
        log_probs = self.policy.distribution(batch.inputs).log_prob(batch.actions)
        if log_probs.dim() > 1:
            log_probs = log_probs.sum(-1)
        advantages = (batch.advantages - batch.advantages.mean()) / (batch.advantages.std() + 1e-8)
        policy_loss = -(log_probs * advantages).mean()
        value_loss = (self.values(batch.inputs) - batch.returns).pow(2).mean()
        self.optimizer.zero_grad()
        (policy_loss + 0.5 * value_loss).backward()
        self.optimizer.step()
        self.updates += 1
        return {"loss/policy": float(policy_loss), "loss/value": float(value_loss), "toy/updates": self.updates}

    def state_dict(self) -> dict[str, Any]:
        return {"policy": self.policy.state_dict(), "baseline": self.baseline.state_dict(),
                "optimizer": self.optimizer.state_dict(), "updates": self.updates}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.policy.load_state_dict(state["policy"])
        self.baseline.load_state_dict(state["baseline"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.updates = int(state["updates"])


def _build(config: ToyConfig, context: AgentContext) -> ToyReinforce:
    return ToyReinforce(context.layout, config)


def _not_guided(facts: RunFacts) -> bool:
    return facts.obs != "guided"


BUILDER = register(AlgorithmBuilder(
    name="toy-reinforce", section="toy_reinforce", config=ToyConfig, family="on-policy", policy_spec=toy_spec,
    build=_build, summary="REINFORCE with a baseline (a test plugin)",
    constraints=(Constraint(_not_guided, "toy-reinforce takes obs full or partial"),),
    presets={"cartpole": Preset(tasks=frozenset({"cartpole"}), fields={"batch_steps": 128})},
), replace=True)
