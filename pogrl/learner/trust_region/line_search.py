"""TRPO's backtracking line search along a full step scaled to the KL bound."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import torch


class LineSearchResult(NamedTuple):
    params: torch.Tensor | None  # the accepted parameters, None when every step was refused
    steps: int  # evaluations made (1 = the full step was accepted)


def backtracking_line_search(
    evaluate: Callable[[torch.Tensor], tuple[float, float]],
    start: torch.Tensor,
    full_step: torch.Tensor,
    surrogate_before: float,
    max_kl: float,
    max_steps: int = 10,
    shrink: float = 0.5,
) -> LineSearchResult:
    """Try start + shrink^k full_step for k = 0..max_steps-1; accept the first one whose losses are
    finite, whose KL is at most `max_kl` and whose surrogate did not decrease (as the reference)."""
    fraction = 1.0
    for step in range(1, max_steps + 1):
        candidate = start + fraction * full_step
        surr, kl = evaluate(candidate)
        if math.isfinite(surr) and math.isfinite(kl) and kl <= max_kl and surr - surrogate_before >= 0:
            return LineSearchResult(candidate, step)
        fraction *= shrink
    return LineSearchResult(None, max_steps)
