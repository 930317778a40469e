"""TRPO settings; defaults are the paper's (supplementary table) and the lab's reference code."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from pogrl.learner.views import CriticView


@dataclass(frozen=True)
class TRPOConfig:
    batch_steps: int = 5000  # samples per update (5000 LunarLander/RockSample, 2000 MuJoCo in the paper)
    gamma: float = 0.99  # discount
    gae_lambda: float = 0.98  # GAE lambda
    hidden: tuple[int, ...] = (32, 32)  # hidden layer widths, policy and value networks
    activation: Literal["tanh", "relu"] = "tanh"
    critic_view: CriticView = "same"  # "full": asymmetric critic, the value function sees the full-view history
    obs_norm: bool = True  # standardise the inputs with running statistics (the lab's baselines obfilter)
    max_kl: float = 0.01  # trust region: bound on the mean KL(old || new)
    kl_tolerance: float = 1.5  # the line search accepts KL <= kl_tolerance * max_kl (reference: 1.5)
    cg_iters: int = 10  # conjugate-gradient iterations for F^-1 g
    cg_damping: float = 0.1  # added to the Fisher-vector product: (F + damping I) v
    fvp_subsample: int = 5  # the Fisher-vector product uses every k-th sample (reference: 5)
    line_search_steps: int = 10  # backtracking evaluations before the step is rejected
    line_search_shrink: float = 0.5  # step fraction multiplier per backtrack
    vf_iters: int = 5  # value-function epochs per update
    vf_lr: float = 1e-3  # value-function Adam step size
    vf_minibatch: int = 64  # value-function minibatch size

    def __post_init__(self) -> None:
        for name in ("batch_steps", "cg_iters", "fvp_subsample", "line_search_steps", "vf_iters", "vf_minibatch"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1")
        if self.max_kl <= 0 or self.kl_tolerance < 1 or not 0 < self.line_search_shrink < 1:
            raise ValueError("need max_kl > 0, kl_tolerance >= 1 and 0 < line_search_shrink < 1")
