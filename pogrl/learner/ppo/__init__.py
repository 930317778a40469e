"""Proximal policy optimisation."""

from pogrl.learner.ppo.agent import PPO
from pogrl.learner.ppo.config import PPOConfig
from pogrl.learner.ppo.learning import ppo_loss, ppo_update
from pogrl.learner.ppo.networks import ActorCritic

__all__ = ["PPO", "ActorCritic", "PPOConfig", "ppo_loss", "ppo_update"]
