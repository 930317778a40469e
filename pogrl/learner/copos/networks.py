"""COPOS's view of a PolicyNet: non-linear features phi_beta(s) and log-linear parameters theta.

The published policy stays a plain PolicyNet (parameter names `body.*`, `log_std`), so actors
rebuild it from its PolicySpec. COPOS works on a flat vector `[beta, theta]` derived from it:
`beta` is every hidden layer's parameters; `theta` is the last Linear layer acting on the
features `[phi_beta(s), 1]` (the bias is the weight of a constant feature).

- categorical: theta = (weight, bias) of the logits layer, so pi(a|s) = softmax(phi^T theta).
- Gaussian: theta = the natural parameters (precision Sigma^-1 as a diagonal, K^T Sigma^-1 for
  the [h+1, a] mean matrix K^T), as the reference's CompatibleMlpPolicy. The mean is
  phi^T K^T, log_std = -log(precision) / 2; the Fisher matrix and the natural gradient are taken
  in these coordinates, which is what makes the theta update exact for the log-linear part.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import torch
from torch import nn
from torch.distributions import Categorical, Distribution, Independent, Normal
from torch.func import functional_call, jvp
from torch.nn.utils import parameters_to_vector, vector_to_parameters

from pogrl.learner.trust_region.flat import unflatten
from pogrl.policy.networks import PolicyNet


class CompatiblePolicy(ABC):
    """Shared part: the hidden layers as a function of the flat beta vector."""

    def __init__(self, policy: PolicyNet) -> None:
        self.policy = policy
        body = policy.body
        hidden, head = body[:-1], body[-1]
        if not isinstance(hidden, nn.Sequential) or not isinstance(head, nn.Linear):
            raise TypeError("a PolicyNet body is an nn.Sequential ending in an nn.Linear")
        self.hidden: nn.Sequential = hidden
        self.head: nn.Linear = head
        named = list(self.hidden.named_parameters())
        self.beta_names = [name for name, _ in named]
        self.beta_params = [param for _, param in named]
        self.beta_shapes = [p.shape for p in self.beta_params]
        self.beta_len = sum(p.numel() for p in self.beta_params)
        self.feature_dim = self.head.in_features
        self.action_dim = self.head.out_features

    # --- provided by the kinds (discrete, Gaussian) ---
    theta_len: int

    @abstractmethod
    def get_theta(self) -> torch.Tensor:
        """The log-linear part as one flat vector."""

    @abstractmethod
    def set_theta(self, theta: torch.Tensor) -> None:
        """Write a flat log-linear part back into the policy's parameters."""

    @abstractmethod
    def distribution(self, flat: torch.Tensor, inputs: torch.Tensor) -> Distribution:
        """The policy's distribution at [beta, theta] = flat, as a differentiable function of it."""

    def valid(self, flat: torch.Tensor) -> bool:
        """Whether the parameters define a proper distribution (finite; positive precision)."""
        return bool(torch.isfinite(flat).all())

    # --- flat vectors ---
    def get(self) -> torch.Tensor:
        if not self.beta_params:  # no hidden layers
            return self.get_theta()
        return torch.cat([parameters_to_vector(self.beta_params).detach(), self.get_theta()])

    def set(self, flat: torch.Tensor) -> None:
        """The hidden layers' parameters become views of a copy of `flat`'s beta part (`vector_to_parameters`)."""
        theta, beta = self.split(flat)
        vector_to_parameters(beta.detach().clone(), self.beta_params)
        self.set_theta(theta)

    def split(self, flat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(theta, beta) parts of a flat vector (parameters or a direction w)."""
        return flat[self.beta_len :], flat[: self.beta_len]

    def join(self, theta: torch.Tensor, beta: torch.Tensor) -> torch.Tensor:
        return torch.cat([beta, theta])

    def features(self, beta: torch.Tensor, inputs: torch.Tensor) -> torch.Tensor:
        """phi_beta(s), [n, feature_dim] (the (standardised) inputs themselves without hidden layers)."""
        inputs = self.policy.normalize(inputs)
        if self.beta_len == 0:
            return inputs
        tensors = dict(zip(self.beta_names, unflatten(beta, self.beta_shapes), strict=True))
        out: torch.Tensor = functional_call(self.hidden, tensors, (inputs,), strict=True)
        return out

    def feature_jvp(self, beta: torch.Tensor, inputs: torch.Tensor, w_beta: torch.Tensor) -> torch.Tensor:
        """(d phi_beta(s) / d beta) w_beta, [n, feature_dim]."""
        if self.beta_len == 0:
            return torch.zeros(len(inputs), self.feature_dim)
        tangent = jvp(lambda b: self.features(b, inputs), (beta.detach(),), (w_beta.detach(),))[1]
        return torch.as_tensor(tangent).detach()


class DiscreteCompatible(CompatiblePolicy):
    """theta = [logits weight (A x h), logits bias (A)]."""

    def __init__(self, policy: PolicyNet) -> None:
        super().__init__(policy)
        self.theta_len = self.head.weight.numel() + self.head.bias.numel()

    def get_theta(self) -> torch.Tensor:
        return parameters_to_vector([self.head.weight, self.head.bias]).detach()

    def set_theta(self, theta: torch.Tensor) -> None:
        vector_to_parameters(theta.detach().clone(), [self.head.weight, self.head.bias])

    def logits(self, flat: torch.Tensor, inputs: torch.Tensor) -> torch.Tensor:
        theta, beta = self.split(flat)
        weight, bias = unflatten(theta, [self.head.weight.shape, self.head.bias.shape])
        return self.features(beta, inputs) @ weight.T + bias

    def distribution(self, flat: torch.Tensor, inputs: torch.Tensor) -> Distribution:
        return Categorical(logits=self.logits(flat, inputs))

    def compatible_values(self, flat: torch.Tensor, inputs: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
        """F_w(s, a) = w^T grad psi(s, a) for the logits psi, [n, A] (a Jacobian-vector product)."""
        tangent = jvp(lambda x: self.logits(x, inputs), (flat.detach(),), (w.detach(),))[1]
        return torch.as_tensor(tangent).detach()


class GaussianCompatible(CompatiblePolicy):
    """theta = [precision (a), K^T precision ((h+1) x a)] for a diagonal Gaussian."""

    def __init__(self, policy: PolicyNet) -> None:
        super().__init__(policy)
        self.theta_len = self.action_dim + (self.feature_dim + 1) * self.action_dim

    def natural(self, theta: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(precision [a], K^T precision [h+1, a])."""
        prec = theta[: self.action_dim]
        ktprec = theta[self.action_dim :].reshape(self.feature_dim + 1, self.action_dim)
        return prec, ktprec

    def get_theta(self) -> torch.Tensor:
        with torch.no_grad():
            prec = torch.exp(-2.0 * self.policy.log_std)
            kt = torch.cat([self.head.weight.T, self.head.bias[None, :]])
            return torch.cat([prec, (kt * prec).reshape(-1)])

    def set_theta(self, theta: torch.Tensor) -> None:
        prec, ktprec = self.natural(theta)
        kt = ktprec / prec
        with torch.no_grad():
            self.policy.log_std.copy_(-0.5 * torch.log(prec))
            self.head.weight.copy_(kt[:-1].T)
            self.head.bias.copy_(kt[-1])

    def valid(self, flat: torch.Tensor) -> bool:
        theta, _ = self.split(flat)
        prec, _ = self.natural(theta)
        return super().valid(flat) and bool((prec > 1e-12).all() and (prec < 1e12).all())

    def padded_features(self, beta: torch.Tensor, inputs: torch.Tensor) -> torch.Tensor:
        phi = self.features(beta, inputs)
        return torch.cat([phi, torch.ones(len(phi), 1, dtype=phi.dtype)], dim=1)

    def distribution(self, flat: torch.Tensor, inputs: torch.Tensor) -> Distribution:
        theta, beta = self.split(flat)
        prec, ktprec = self.natural(theta)
        mean = self.padded_features(beta, inputs) @ (ktprec / prec)
        std = prec.rsqrt().expand_as(mean)
        return Independent(Normal(mean, std, validate_args=False), 1, validate_args=False)


def compatible_policy(policy: PolicyNet) -> DiscreteCompatible | GaussianCompatible:
    return DiscreteCompatible(policy) if policy.spec.kind == "categorical" else GaussianCompatible(policy)
