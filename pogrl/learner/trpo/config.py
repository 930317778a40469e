"""TRPO settings; defaults are the paper's (supplementary table) and the lab's reference code."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from pogrl.learner.views import CriticView


@dataclass(frozen=True)
class TRPOConfig:
    batch_steps: int = 5000
    """Samples per update (5000 LunarLander/RockSample, 2000 MuJoCo in the paper)."""
    gamma: float = 0.99
    """Discount."""
    gae_lambda: float = 0.98
    """GAE lambda."""
    hidden: tuple[int, ...] = (32, 32)
    """Hidden layer widths, policy and value networks."""
    activation: Literal["tanh", "relu"] = "tanh"
    """Hidden-layer nonlinearity."""
    critic_view: CriticView = "same"
    """same: the value function sees the acting view's history; full: an asymmetric critic, it sees the
    full-view history."""
    obs_norm: bool = True
    """Standardise the inputs with running statistics (the lab's baselines obfilter)."""
    max_kl: float = 0.01
    """Trust region: bound on the mean KL(old || new)."""
    kl_tolerance: float = 1.5
    """The line search accepts KL <= kl_tolerance * max_kl (reference: 1.5)."""
    cg_iters: int = 10
    """Conjugate-gradient iterations for F^-1 g."""
    cg_damping: float = 0.1
    """Added to the Fisher-vector product: (F + damping I) v."""
    fvp_subsample: int = 5
    """The Fisher-vector product uses every k-th sample (reference: 5)."""
    line_search_steps: int = 10
    """Backtracking evaluations before the step is rejected."""
    line_search_shrink: float = 0.5
    """Step fraction multiplier per backtrack."""
    vf_iters: int = 5
    """Value-function epochs per update."""
    vf_lr: float = 1e-3
    """Value-function Adam step size."""
    vf_minibatch: int = 64
    """Value-function minibatch size."""
    value_fit: Literal["numpy", "torch"] = "numpy"
    """How the value network is fitted: numpy (pogrl.learner.trust_region.numpy_regression: the same minibatch Adam
    steps, written back into the torch module and optimiser; a COPOS update 1.5-1.9x faster at the paper's sizes)
    or torch (autograd and torch.optim.Adam); checkpoints are the same either way."""

    def __post_init__(self) -> None:
        for name in ("batch_steps", "cg_iters", "fvp_subsample", "line_search_steps", "vf_iters", "vf_minibatch"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1")
        if self.value_fit not in ("numpy", "torch"):
            raise ValueError(f"value_fit must be 'numpy' or 'torch', got {self.value_fit!r}")
        if self.max_kl <= 0 or self.kl_tolerance < 1 or not 0 < self.line_search_shrink < 1:
            raise ValueError("need max_kl > 0, kl_tolerance >= 1 and 0 < line_search_shrink < 1")
