"""Soft actor-critic with a replay buffer that keeps both views (pogrl.learner.replay)."""

from typing import TYPE_CHECKING

from pogrl.learner.lazy import lazy_exports
from pogrl.learner.sac.config import CriticView, SACConfig

if TYPE_CHECKING:
    from pogrl.learner.sac.agent import DIAGNOSTICS, SAC
    from pogrl.learner.sac.learning import actor_loss, critic_loss, critic_target, polyak_update, temperature_grad
    from pogrl.learner.sac.networks import QEnsemble, policy_spec, squashed_policy

__all__ = [
    "DIAGNOSTICS",
    "SAC",
    "CriticView",
    "QEnsemble",
    "SACConfig",
    "actor_loss",
    "critic_loss",
    "critic_target",
    "policy_spec",
    "polyak_update",
    "squashed_policy",
    "temperature_grad",
]

__getattr__ = lazy_exports(__name__, {
    "DIAGNOSTICS": "pogrl.learner.sac.agent",
    "SAC": "pogrl.learner.sac.agent",
    "actor_loss": "pogrl.learner.sac.learning",
    "critic_loss": "pogrl.learner.sac.learning",
    "critic_target": "pogrl.learner.sac.learning",
    "polyak_update": "pogrl.learner.sac.learning",
    "temperature_grad": "pogrl.learner.sac.learning",
    "QEnsemble": "pogrl.learner.sac.networks",
    "policy_spec": "pogrl.learner.sac.networks",
    "squashed_policy": "pogrl.learner.sac.networks",
})
