"""The Fisher-vector product as the Hessian of the mean KL times a vector (double backward)."""

from __future__ import annotations

from collections.abc import Callable

import torch


def fisher_vector_product(
    kl_fn: Callable[[torch.Tensor], torch.Tensor], x: torch.Tensor, damping: float
) -> Callable[[torch.Tensor], torch.Tensor]:
    """v -> (d^2 kl_fn / dx^2 at x) v + damping v.

    `kl_fn` maps a flat parameter vector to the mean KL(old || new) on a sample, with the old
    distribution held fixed, so its Hessian at the old parameters is the Fisher matrix. The
    gradient graph is built once and reused for every product.
    """
    point = x.detach().clone().requires_grad_(True)
    (grad,) = torch.autograd.grad(kl_fn(point), point, create_graph=True)

    def product(v: torch.Tensor) -> torch.Tensor:
        (hv,) = torch.autograd.grad(torch.dot(grad, v.detach()), point, retain_graph=True)
        return hv.detach() + damping * v

    return product
