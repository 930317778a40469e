"""Views of a flat parameter vector in given shapes: what torch's `parameters_to_vector` and
`vector_to_parameters` (`torch.nn.utils`) leave out, for `torch.func.functional_call`."""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch


def unflatten(flat: torch.Tensor, shapes: Sequence[torch.Size]) -> list[torch.Tensor]:
    """Views of `flat` cut into `shapes`, in `parameters_to_vector`'s order (autograd flows through them)."""
    sizes = [math.prod(shape) for shape in shapes]
    if sum(sizes) != flat.numel():
        raise ValueError(f"flat vector has {flat.numel()} entries, the shapes need {sum(sizes)}")
    return [part.view(shape) for part, shape in zip(flat.split(sizes), shapes, strict=True)]
