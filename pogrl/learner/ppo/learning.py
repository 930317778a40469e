"""The PPO update: clipped surrogate, value regression, minibatch epochs."""

from __future__ import annotations

import torch

from pogrl.learner.minibatches import minibatch_epochs
from pogrl.learner.ppo.config import PPOConfig
from pogrl.learner.ppo.networks import ActorCritic
from pogrl.learner.rollout import RolloutBatch


def ppo_loss(model: ActorCritic, batch: RolloutBatch, config: PPOConfig) -> tuple[torch.Tensor, dict[str, float]]:
    """The loss on one minibatch and its diagnostics."""
    dist = model.policy.distribution(batch.inputs)
    log_probs = dist.log_prob(batch.actions)
    advantages = batch.advantages
    if config.normalize_advantages and len(advantages) > 1:
        advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    log_ratio = log_probs - batch.log_probs
    ratio = log_ratio.exp()
    surrogate = torch.min(ratio * advantages, ratio.clamp(1 - config.clip, 1 + config.clip) * advantages)
    policy_loss = -surrogate.mean()
    value_loss = (model.value(batch.value_inputs) - batch.returns).pow(2).mean()
    entropy = dist.entropy().mean()
    loss = policy_loss + config.value_coef * value_loss - config.entropy_coef * entropy
    with torch.no_grad():
        approx_kl = ((ratio - 1) - log_ratio).mean().item()
        clip_fraction = ((ratio - 1).abs() > config.clip).float().mean().item()
    info = {
        "loss/policy": policy_loss.item(),
        "loss/value": value_loss.item(),
        "policy/entropy": entropy.item(),
        "policy/kl": approx_kl,
        "policy/clip_fraction": clip_fraction,
    }
    return loss, info


def ppo_update(
    model: ActorCritic,
    optimizer: torch.optim.Optimizer,
    batch: RolloutBatch,
    config: PPOConfig,
    generator: torch.Generator,
) -> dict[str, float]:
    """Epochs of shuffled minibatches; returns the mean of each diagnostic over the last epoch."""
    return minibatch_epochs(
        batch.size, config.minibatches, config.epochs, generator,
        lambda idx: ppo_loss(model, batch.subset(idx), config), model, optimizer, config.max_grad_norm,
    )
