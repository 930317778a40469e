"""COPOS's line search on eta: bisection of a ratio, keeping the best surrogate inside the KL bound."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import torch


class EtaSearch(NamedTuple):
    eta: float  # the accepted eta (the input eta when nothing was accepted)
    params: torch.Tensor | None  # parameters of the accepted eta, None when rejected
    steps: int


def eta_search(
    judge: Callable[[torch.Tensor], tuple[float, float]],
    params_for: Callable[[float], torch.Tensor],
    eta: float,
    eps: float,
    steps: int = 10,
    min_ratio: float = 0.1,
    max_ratio: float = 10.0,
) -> EtaSearch:
    """Bisection over eta' = ratio * eta, ratio in [min_ratio, max_ratio], from max_ratio (the
    smallest step, a larger eta means a smaller KL) down: a KL within eps moves the upper end to
    the ratio, a violation (or invalid parameters: NaN) moves the lower end. The best surrogate
    among the candidates with KL <= eps wins; none (or its KL not below eps) means reject, as the
    reference's `eta_search`. `judge(params)` is (surrogate, KL), NaN for invalid parameters."""
    ratio = max_ratio
    best_gain, best_kl, best_eta, best_params = -math.inf, math.nan, eta, None
    for _ in range(steps):
        candidate_eta = ratio * eta
        params = params_for(candidate_eta)
        gain, kl = judge(params)
        if math.isfinite(kl) and kl <= eps:
            if math.isfinite(gain) and gain > best_gain:
                best_gain, best_kl, best_eta, best_params = gain, kl, candidate_eta, params
            max_ratio = ratio
        else:
            min_ratio = ratio
        ratio = 0.5 * (max_ratio + min_ratio)
    if best_params is None or not best_kl < eps:
        return EtaSearch(eta, None, steps)
    return EtaSearch(best_eta, best_params, steps)
