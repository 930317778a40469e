"""What COPOS and TRPO share in the algorithm registry: their policy spec, constraint and MuJoCo preset."""

from __future__ import annotations

from typing import Any

from pogrl.learner.registry import Constraint, Preset, RunFacts, single_learner
from pogrl.policy.history import HistoryLayout
from pogrl.proto import PolicySpec

MASKED_MUJOCO_GROUP = "masked-mujoco"  # a task group (pogrl/services/config/presets.py names its tasks)


def trust_region_policy_spec(config: Any, layout: HistoryLayout) -> PolicySpec:
    from pogrl.learner.trust_region.networks import policy_spec  # torch-heavy module; the spec is not

    return policy_spec(layout, config.hidden, config.activation, config.obs_norm)


def _no_policy_lag(facts: RunFacts) -> bool:
    return not facts.max_policy_lag


def no_policy_lag(name: str) -> Constraint:
    return Constraint(_no_policy_lag, f"max_policy_lag must be 0 for {name}: its trust region takes the current "
                                      "policy as the one that acted the batch")


def one_learner(name: str) -> Constraint:
    return single_learner(name, "its conjugate-gradient step, line search and value fit are not all-reduced "
                                "across a learner group")


def mujoco_batch_preset(**extra: Any) -> Preset:
    return Preset(tasks=frozenset({MASKED_MUJOCO_GROUP}), fields={"batch_steps": 2000, **extra},
                  why="the paper's supplementary table: batches of 2000 steps on the MuJoCo tasks")
