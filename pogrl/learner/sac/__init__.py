"""Soft actor-critic with a replay buffer that keeps both views (pogrl.learner.replay)."""

from pogrl.learner.sac.agent import DIAGNOSTICS, SAC
from pogrl.learner.sac.config import CriticView, SACConfig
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
