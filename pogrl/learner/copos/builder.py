"""COPOS in the algorithm registry."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from pogrl.learner.copos.config import COPOSConfig
from pogrl.learner.registry import AgentContext, AlgorithmBuilder
from pogrl.learner.trust_region.builder import (
    mujoco_batch_preset,
    no_policy_lag,
    one_learner,
    trust_region_policy_spec,
)


def _build(config: COPOSConfig, context: AgentContext) -> Any:
    from pogrl.learner.copos.agent import COPOS  # torch: only the learner builds an agent

    return COPOS(context.layout, config)


def _resolve(config: COPOSConfig, steps: int) -> COPOSConfig:
    """The planned samples default to the run's budget."""
    return config if config.total_steps is not None else replace(config, total_steps=steps)


BUILDER = AlgorithmBuilder(
    name="copos", section="copos", config=COPOSConfig, family="on-policy", policy_spec=trust_region_policy_spec,
    build=_build, resolve=_resolve, constraints=(no_policy_lag("copos"), one_learner("copos")),
    presets={"mujoco": mujoco_batch_preset(entropy_exact_continuous=True)},
    preload=("pogrl.learner.copos.agent",),
    summary="compatible policy search (the paper's main algorithm): KL and entropy bounds, natural gradient",
)
