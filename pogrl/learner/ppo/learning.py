"""The PPO update: clipped surrogate, value regression, minibatch epochs."""

from __future__ import annotations

import math
from collections.abc import Callable

import torch

from pogrl.learner.minibatches import minibatch_epochs
from pogrl.learner.ppo.config import PPOConfig
from pogrl.learner.ppo.networks import ActorCritic
from pogrl.learner.rollout import RolloutBatch
from pogrl.policy.networks import PolicyNet

LOG_2PI = math.log(2.0 * math.pi)
DIAGNOSTICS = ("loss/policy", "loss/value", "policy/entropy", "policy/kl", "policy/clip_fraction")


def log_prob_entropy(
    policy: PolicyNet, inputs: torch.Tensor, actions: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Per row: the log-probability of `actions` and the entropy under `policy` (categorical or diagonal
    Gaussian), the closed forms of `policy.distribution`'s, without building torch.distributions objects (their
    construction and argument checks cost a fifth of a minibatch step on the CPU)."""
    out = policy.body(policy.normalize(inputs))
    if policy.spec.kind == "categorical":
        log_p = out.log_softmax(-1)
        return log_p.gather(-1, actions.long().unsqueeze(-1)).squeeze(-1), -(log_p.exp() * log_p).sum(-1)
    if policy.spec.kind != "gaussian":
        raise ValueError(f"PPO trains categorical or Gaussian policies, not {policy.spec.kind}")
    log_std = policy.log_std
    z = (actions - out) * torch.exp(-log_std)
    log_probs = (-0.5 * z.square() - log_std).sum(-1) - 0.5 * LOG_2PI * out.shape[-1]
    entropy = (0.5 + 0.5 * LOG_2PI + log_std).sum().expand(out.shape[0])
    return log_probs, entropy


def ppo_loss(model: ActorCritic, batch: RolloutBatch, config: PPOConfig) -> tuple[torch.Tensor, dict[str, float]]:
    """The loss on one minibatch and its diagnostics."""
    log_probs, entropies = log_prob_entropy(model.policy, batch.inputs, batch.actions)
    advantages = batch.advantages
    if config.normalize_advantages and len(advantages) > 1:
        advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    log_ratio = log_probs - batch.log_probs
    ratio = log_ratio.exp()
    surrogate = torch.min(ratio * advantages, ratio.clamp(1 - config.clip, 1 + config.clip) * advantages)
    policy_loss = -surrogate.mean()
    value_loss = (model.value(batch.value_inputs) - batch.returns).pow(2).mean()
    entropy = entropies.mean()
    loss = policy_loss + config.value_coef * value_loss - config.entropy_coef * entropy
    with torch.no_grad():  # one read of the five, not five
        approx_kl = ((ratio - 1) - log_ratio).mean()
        clip_fraction = ((ratio - 1).abs() > config.clip).float().mean()
        values = torch.stack([policy_loss, value_loss, entropy, approx_kl, clip_fraction]).tolist()
    return loss, dict(zip(DIAGNOSTICS, values, strict=True))


def ppo_update(
    model: ActorCritic,
    optimizer: torch.optim.Optimizer,
    batch: RolloutBatch,
    config: PPOConfig,
    generator: torch.Generator,
    grad_hook: Callable[[torch.optim.Optimizer], None] | None = None,
) -> dict[str, float]:
    """Epochs of shuffled minibatches; returns the mean of each diagnostic over the last epoch."""
    return minibatch_epochs(
        batch.size, config.minibatches, config.epochs, generator,
        lambda idx: ppo_loss(model, batch.subset(idx), config), model, optimizer, config.max_grad_norm, grad_hook,
    )
