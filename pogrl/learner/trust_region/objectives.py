"""The quantities a trust-region step is judged by: surrogate gain, mean KL, mean entropy."""

from __future__ import annotations

import torch
from torch.distributions import Categorical, Distribution, Independent, Normal, kl_divergence


def standardize(advantages: torch.Tensor) -> torch.Tensor:
    """Zero mean, unit standard deviation over the whole batch (a single sample is only centred)."""
    centred = advantages - advantages.mean()
    return centred / (advantages.std() + 1e-8) if len(advantages) > 1 else centred


def surrogate(dist: Distribution, actions: torch.Tensor, old_log_probs: torch.Tensor, advantages: torch.Tensor
              ) -> torch.Tensor:
    """mean(pi(a|s) / pi_old(a|s) * A): the importance-ratio surrogate gain (to maximise)."""
    return ((dist.log_prob(actions) - old_log_probs).exp() * advantages).mean()


def mean_kl(old: Distribution, new: Distribution) -> torch.Tensor:
    """mean_s KL(old(.|s) || new(.|s))."""
    return kl_divergence(old, new).mean()


def old_distribution(dist: Distribution) -> Distribution:
    """A copy of `dist` that carries no gradient (the fixed old policy of a KL)."""
    if isinstance(dist, Categorical):
        return Categorical(logits=dist.logits.detach())
    if isinstance(dist, Independent) and isinstance(dist.base_dist, Normal):
        base = dist.base_dist
        return Independent(Normal(base.loc.detach(), base.scale.detach()), dist.reinterpreted_batch_ndims)
    raise TypeError(f"unsupported distribution {type(dist).__name__}")
