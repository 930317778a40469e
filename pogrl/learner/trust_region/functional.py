"""A PolicyNet as a function of one flat parameter vector (for gradients, FVPs and line searches)."""

from __future__ import annotations

import torch
from torch.distributions import Categorical, Distribution, Independent, Normal
from torch.func import functional_call
from torch.nn.utils import parameters_to_vector, vector_to_parameters

from pogrl.learner.trust_region.flat import unflatten
from pogrl.policy.networks import PolicyNet


class FlatPolicy:
    """All of a PolicyNet's parameters, in `named_parameters` order, as one vector.

    `distribution(flat, inputs)` is `PolicyNet.distribution` with the parameters taken from `flat`.
    """

    def __init__(self, policy: PolicyNet) -> None:
        self.policy = policy
        self.names = [name for name, _ in policy.named_parameters()]
        self.params = [param for _, param in policy.named_parameters()]
        self.shapes = [p.shape for p in self.params]

    def get(self) -> torch.Tensor:
        return parameters_to_vector(self.params).detach()

    def set(self, flat: torch.Tensor) -> None:
        """The parameters become views of a copy of `flat` (`vector_to_parameters` rebinds their `.data`)."""
        vector_to_parameters(flat.detach().clone(), self.params)

    def distribution(self, flat: torch.Tensor, inputs: torch.Tensor) -> Distribution:
        tensors = dict(zip(self.names, unflatten(flat, self.shapes), strict=True))
        body = {name.removeprefix("body."): t for name, t in tensors.items() if name.startswith("body.")}
        out = functional_call(self.policy.body, body, (self.policy.normalize(inputs),), strict=True)
        if self.policy.spec.kind == "categorical":
            return Categorical(logits=out)
        return Independent(Normal(out, tensors["log_std"].exp().expand_as(out)), 1)
