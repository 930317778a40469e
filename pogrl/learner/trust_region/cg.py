"""Conjugate gradient for F x = b with F given only as a matrix-vector product."""

from __future__ import annotations

from collections.abc import Callable

import torch


def conjugate_gradient(
    matvec: Callable[[torch.Tensor], torch.Tensor], b: torch.Tensor, iters: int = 10, residual_tol: float = 1e-10
) -> torch.Tensor:
    """Approximately solve F x = b for symmetric positive definite F, starting from x = 0.

    Stops after `iters` iterations or once the squared residual drops below `residual_tol` (the
    OpenAI-baselines `cg` used by the reference TRPO/COPOS code).
    """
    x = torch.zeros_like(b)
    r = b.clone()
    p = b.clone()
    rr = torch.dot(r, r)
    for _ in range(iters):
        if rr < residual_tol:
            break
        fp = matvec(p)
        alpha = rr / torch.dot(p, fp)
        x = x + alpha * p
        r = r - alpha * fp
        rr_new = torch.dot(r, r)
        p = r + (rr_new / rr) * p
        rr = rr_new
    return x
