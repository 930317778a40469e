"""TRPO in the algorithm registry."""

from __future__ import annotations

from typing import Any

from pogrl.learner.registry import AgentContext, AlgorithmBuilder
from pogrl.learner.trpo.config import TRPOConfig
from pogrl.learner.trust_region.builder import (
    mujoco_batch_preset,
    no_policy_lag,
    one_learner,
    trust_region_policy_spec,
)


def _build(config: TRPOConfig, context: AgentContext) -> Any:
    from pogrl.learner.trpo.agent import TRPO  # torch: only the learner builds an agent

    return TRPO(context.layout, config)


BUILDER = AlgorithmBuilder(
    name="trpo", section="trpo", config=TRPOConfig, family="on-policy", policy_spec=trust_region_policy_spec,
    build=_build, constraints=(no_policy_lag("trpo"), one_learner("trpo")), presets={"mujoco": mujoco_batch_preset()},
    preload=("pogrl.learner.trpo.agent",),
    summary="trust-region policy optimisation (a KL bound, natural gradient, line search)",
)
