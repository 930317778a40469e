"""Flat parameter vectors: one 1-D tensor for a list of shaped tensors, and back."""

from __future__ import annotations

from collections.abc import Sequence

import torch


def flatten(tensors: Sequence[torch.Tensor]) -> torch.Tensor:
    """Concatenate tensors into one detached 1-D tensor (an empty list gives an empty vector)."""
    if not tensors:
        return torch.zeros(0)
    return torch.cat([t.detach().reshape(-1) for t in tensors])


def unflatten(flat: torch.Tensor, shapes: Sequence[torch.Size]) -> list[torch.Tensor]:
    """Views of `flat` cut into `shapes` (autograd flows through them)."""
    sizes = [int(torch.Size(shape).numel()) for shape in shapes]
    if sum(sizes) != flat.numel():
        raise ValueError(f"flat vector has {flat.numel()} entries, the shapes need {sum(sizes)}")
    out, offset = [], 0
    for shape, size in zip(shapes, sizes, strict=True):
        out.append(flat[offset : offset + size].reshape(shape))
        offset += size
    return out


def assign(params: Sequence[torch.nn.Parameter], flat: torch.Tensor) -> None:
    """Copy a flat vector into parameters in place."""
    with torch.no_grad():
        for param, value in zip(params, unflatten(flat, [p.shape for p in params]), strict=True):
            param.copy_(value)
