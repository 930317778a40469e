"""PPO in the algorithm registry."""

from __future__ import annotations

from typing import Any

from pogrl.learner.ppo.config import PPOConfig
from pogrl.learner.registry import AgentContext, AlgorithmBuilder
from pogrl.policy.history import HistoryLayout
from pogrl.proto import PolicySpec


def ppo_policy_spec(config: PPOConfig, layout: HistoryLayout) -> PolicySpec:
    return PolicySpec(kind="categorical" if layout.discrete else "gaussian", input_dim=layout.input_dim,
                      action_dim=layout.action_dim, hidden=list(config.hidden), activation=config.activation,
                      obs_norm=config.obs_norm)


def _build(config: PPOConfig, context: AgentContext) -> Any:
    from pogrl.learner.ppo.agent import PPO  # torch: only the learner builds an agent

    return PPO(context.layout, config)


BUILDER = AlgorithmBuilder(name="ppo", section="ppo", config=PPOConfig, family="on-policy",
                           policy_spec=ppo_policy_spec, build=_build,
                           preload=("pogrl.learner.ppo.agent",), data_parallel=True,
                           summary="PPO, clipped surrogate, on the policy's history window")
