"""The natural gradient w = (F + damping I)^-1 g of the importance-ratio surrogate, by CG."""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import torch
from torch.distributions import Distribution

from pogrl.learner.trust_region.cg import conjugate_gradient
from pogrl.learner.trust_region.fisher import fisher_vector_product
from pogrl.learner.trust_region.objectives import mean_kl, old_distribution, surrogate

DistributionFn = Callable[[torch.Tensor, torch.Tensor], Distribution]


class TrustProblem(NamedTuple):
    """One batch seen from the old parameters x0."""

    x0: torch.Tensor  # flat parameters before the step
    inputs: torch.Tensor
    actions: torch.Tensor
    advantages: torch.Tensor  # standardised
    old: Distribution  # the old policy on every input (no gradient)
    old_log_probs: torch.Tensor
    old_entropy: float  # mean entropy of the old policy on the batch
    surrogate_before: float


def trust_problem(dist_fn: DistributionFn, x0: torch.Tensor, inputs: torch.Tensor, actions: torch.Tensor,
                  advantages: torch.Tensor) -> TrustProblem:
    with torch.no_grad():
        old = old_distribution(dist_fn(x0, inputs))
        old_log_probs = old.log_prob(actions)
        entropy = old.entropy().mean().item()
        before = surrogate(old, actions, old_log_probs, advantages).item()
    return TrustProblem(x0, inputs, actions, advantages, old, old_log_probs, entropy, before)


def evaluate(dist_fn: DistributionFn, problem: TrustProblem, x: torch.Tensor) -> tuple[float, float, float]:
    """(surrogate, mean KL(old || new), mean entropy) at parameters x, on the whole batch."""
    with torch.no_grad():
        dist = dist_fn(x, problem.inputs)
        surr = surrogate(dist, problem.actions, problem.old_log_probs, problem.advantages).item()
        return surr, mean_kl(problem.old, dist).item(), dist.entropy().mean().item()


class NaturalGradient(NamedTuple):
    g: torch.Tensor  # surrogate gradient at x0
    w: torch.Tensor  # CG solution of (F + damping I) w = g (zeros when g is zero)
    fvp: Callable[[torch.Tensor], torch.Tensor] | None  # the damped Fisher-vector product used
    zero: bool  # g was (numerically) zero: no step


def natural_gradient(dist_fn: DistributionFn, problem: TrustProblem, cg_iters: int, damping: float,
                     subsample: int) -> NaturalGradient:
    """g by autograd on the whole batch; F as the Hessian of the mean KL on every `subsample`-th sample."""
    point = problem.x0.detach().clone().requires_grad_(True)
    surr = surrogate(dist_fn(point, problem.inputs), problem.actions, problem.old_log_probs, problem.advantages)
    (g,) = torch.autograd.grad(surr, point)
    if torch.allclose(g, torch.zeros_like(g)):
        return NaturalGradient(g, torch.zeros_like(g), None, True)
    sub_inputs = problem.inputs[::subsample]
    with torch.no_grad():
        old_sub = old_distribution(dist_fn(problem.x0, sub_inputs))
    fvp = fisher_vector_product(lambda x: mean_kl(old_sub, dist_fn(x, sub_inputs)), problem.x0, damping)
    return NaturalGradient(g, conjugate_gradient(fvp, g, cg_iters), fvp, False)
