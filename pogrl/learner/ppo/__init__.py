"""Proximal policy optimisation."""

from typing import TYPE_CHECKING

from pogrl.learner.lazy import lazy_exports
from pogrl.learner.ppo.config import PPOConfig

if TYPE_CHECKING:
    from pogrl.learner.ppo.agent import PPO
    from pogrl.learner.ppo.learning import ppo_loss, ppo_update
    from pogrl.learner.ppo.networks import ActorCritic

__all__ = ["PPO", "ActorCritic", "PPOConfig", "ppo_loss", "ppo_update"]

__getattr__ = lazy_exports(__name__, {
    "PPO": "pogrl.learner.ppo.agent",
    "ActorCritic": "pogrl.learner.ppo.networks",
    "ppo_loss": "pogrl.learner.ppo.learning",
    "ppo_update": "pogrl.learner.ppo.learning",
})
