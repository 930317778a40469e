"""The PPO-LSTM update: the clipped surrogate over whole sequences, masked to their real steps."""

from __future__ import annotations

import torch

from pogrl.learner.ppo_lstm.batch import SequenceBatch
from pogrl.learner.ppo_lstm.config import PPOLSTMConfig
from pogrl.learner.ppo_lstm.networks import RecurrentActorCritic


def ppo_lstm_loss(
    model: RecurrentActorCritic, batch: SequenceBatch, config: PPOLSTMConfig
) -> tuple[torch.Tensor, dict[str, float]]:
    features, critic_features, _ = model.policy.features(batch.frames, batch.state0)
    dist = model.policy.distribution(features)
    mask = batch.mask
    log_probs = dist.log_prob(batch.actions)[mask]
    advantages = batch.advantages[mask]
    if config.normalize_advantages and len(advantages) > 1:
        advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    log_ratio = log_probs - batch.log_probs[mask]
    ratio = log_ratio.exp()
    surrogate = torch.min(ratio * advantages, ratio.clamp(1 - config.clip, 1 + config.clip) * advantages)
    policy_loss = -surrogate.mean()
    value_loss = (model.values(critic_features)[mask] - batch.returns[mask]).pow(2).mean()
    entropy = dist.entropy()[mask].mean()
    loss = policy_loss + config.value_coef * value_loss - config.entropy_coef * entropy
    with torch.no_grad():
        info = {
            "loss/policy": policy_loss.item(),
            "loss/value": value_loss.item(),
            "policy/entropy": entropy.item(),
            "policy/kl": ((ratio - 1) - log_ratio).mean().item(),
            "policy/clip_fraction": ((ratio - 1).abs() > config.clip).float().mean().item(),
        }
    return loss, info


def ppo_lstm_update(
    model: RecurrentActorCritic,
    optimizer: torch.optim.Optimizer,
    batch: SequenceBatch,
    config: PPOLSTMConfig,
    generator: torch.Generator,
) -> dict[str, float]:
    """Epochs of shuffled minibatches of sequences; the mean diagnostics of the last epoch."""
    n_seq = len(batch.state0)
    minibatches = max(1, min(config.minibatches, n_seq))
    size = n_seq // minibatches
    last_epoch: list[dict[str, float]] = []
    for epoch in range(config.epochs):
        order = torch.randperm(n_seq, generator=generator)
        for start in range(0, size * minibatches, size):
            loss, info = ppo_lstm_loss(model, batch.subset(order[start : start + size]), config)
            optimizer.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), config.max_grad_norm)
            optimizer.step()
            if epoch == config.epochs - 1:
                last_epoch.append(info)
    return {key: sum(info[key] for info in last_epoch) / len(last_epoch) for key in last_epoch[0]}
