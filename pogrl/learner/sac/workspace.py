"""Reused output buffers for the explicit SAC update.

The update's activations and gradients are 0.25-1 MB each; allocated afresh every step, glibc
serves them from mmap or trims them back to the system, and each step pays the page faults of
touching them again (300-1000 per update, 6-16% of its CPU time, measured on the 2x256 update). A `Workspace` keeps
one tensor per name and hands the same one back while the shape, dtype and device stay.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch


class Workspace:
    def __init__(self) -> None:
        self._buffers: dict[str, torch.Tensor] = {}

    def get(self, name: str, shape: Sequence[int], like: torch.Tensor) -> torch.Tensor:
        """The buffer `name` of `shape`, with `like`'s dtype and device (contents undefined)."""
        buffer = self._buffers.get(name)
        if buffer is None or buffer.shape != shape or buffer.dtype != like.dtype or buffer.device != like.device:
            buffer = torch.empty(tuple(shape), dtype=like.dtype, device=like.device)
            self._buffers[name] = buffer
        return buffer
