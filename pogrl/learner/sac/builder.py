"""SAC in the algorithm registry."""

from __future__ import annotations

from typing import Any

from pogrl.learner.registry import AgentContext, AlgorithmBuilder, Constraint, Preset, RunFacts
from pogrl.learner.sac.config import SACConfig
from pogrl.learner.trust_region.builder import MASKED_MUJOCO_GROUP
from pogrl.policy.history import HistoryLayout
from pogrl.proto import PolicySpec


def sac_policy_spec(config: SACConfig, layout: HistoryLayout) -> PolicySpec:
    from pogrl.learner.sac.networks import policy_spec  # torch-heavy module; the spec itself is not

    return policy_spec(layout, config)


def _build(config: SACConfig, context: AgentContext) -> Any:
    from pogrl.learner.sac.agent import SAC  # torch: only the learner builds an agent

    return SAC(context.layout, config, context.action_low, context.action_high, seed=context.seed)


def _continuous(facts: RunFacts) -> bool:
    return facts.discrete is not True


MUJOCO_WARMUP = Preset(tasks=frozenset({MASKED_MUJOCO_GROUP}), fields={"learning_starts": 10_000},
                       why="RL Zoo's SAC hyper-parameters for MuJoCo: 10,000 environment steps before the first "
                           "update (SB3's own default is 100)")


BUILDER = AlgorithmBuilder(
    name="sac", section="sac", config=SACConfig, family="off-policy", policy_spec=sac_policy_spec, build=_build,
    constraints=(Constraint(_continuous, "sac supports continuous actions only; this task's are discrete"),),
    preload=("pogrl.learner.sac.agent",), data_parallel=True, presets={"mujoco-warmup": MUJOCO_WARMUP},
    summary="soft actor-critic on a rolling replay that keeps both views",
)
