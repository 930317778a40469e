"""COPOS settings; defaults are the paper's (supplementary table) and the lab's reference code."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from pogrl.learner.views import CriticView

OMEGA_MIN_EXACT = -100.0  # the reference's bound on omega for Gaussian policies (eta_omega_dual.py)


@dataclass(frozen=True)
class COPOSConfig:
    batch_steps: int = 5000
    """Samples per update (5000 LunarLander/RockSample, 2000 MuJoCo in the paper)."""
    gamma: float = 0.99
    """Discount."""
    gae_lambda: float = 0.98
    """GAE lambda."""
    hidden: tuple[int, ...] = (32, 32)
    """Hidden layer widths (the "beta" part), policy and value networks."""
    activation: Literal["tanh", "relu"] = "tanh"
    """Hidden-layer nonlinearity."""
    critic_view: CriticView = "same"
    """same: the value function sees the acting view's history; full: an asymmetric critic, it sees the
    full-view history."""
    obs_norm: bool = True
    """Standardise the inputs with running statistics (the lab's baselines obfilter)."""
    kl: float = 0.01
    """epsilon: the bound on the mean KL(old || new)."""
    entropy_bound_discrete: float | Literal["auto"] = 0.01
    """beta_H for discrete actions: H_new >= H_old - beta_H (paper table); "auto": 2 * H_init / iterations."""
    entropy_bound_continuous: float | Literal["auto"] = "auto"
    """beta_H for continuous actions; "auto": 2 * H_init / iterations (reference)."""
    entropy_exact_continuous: bool = False
    """True: the reference's Gaussian dual (omega >= -100), an equality H_new = H_old - beta_H, so "auto" walks the
    entropy from H_init to -H_init; False: H_new >= H_old - beta_H."""
    total_steps: int | None = None
    """Planned training samples; iterations = ceil(total_steps / batch_steps)."""
    cg_iters: int = 10
    """Conjugate-gradient iterations for w = F^-1 g."""
    cg_damping: float = 0.1
    """Added to the Fisher-vector product: (F + damping I) v."""
    fvp_subsample: int = 5
    """The Fisher-vector product uses every k-th sample (reference: 5)."""
    eta_search_steps: int = 10
    """Bisection steps of the eta line search."""
    eta_ratio_min: float = 0.1
    """The eta line search scales eta by a ratio in [min, max]."""
    eta_ratio_max: float = 10.0
    """The upper end of that ratio."""
    eta_floor_fraction: float = 0.1
    """Not in the reference: eta >= fraction * sqrt(w^T F w / (2 kl)) (TRPO's multiplier), so beta_old + w_beta / eta
    stays finite when only the entropy bound is active (dual eta -> 0)."""
    eta_search_rounds: int | None = None
    """Line search + omega re-fit rounds; None: 1 discrete, 2 Gaussian (reference)."""
    init_eta: float | None = None
    """Dual start point of eta, every iteration; None: 1.0 discrete, 0.5 Gaussian (reference)."""
    init_omega: float | None = None
    """Dual start point of the entropy multiplier; None: 0.5 discrete, 2.0 Gaussian (reference)."""
    entropy_in_line_search: bool = True
    """Not in the reference (False): a candidate eta whose entropy falls below H_old - beta_H counts as a violation too
    (the beta step moves the entropy, which the dual ignores)."""
    final_tolerance: float = 1.5
    """The final step (after the omega re-fit, unchecked in the reference) is kept if KL <= final_tolerance * kl and H
    >= H_old - final_tolerance * beta_H; else the line-search step, else none."""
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
        for name in ("batch_steps", "cg_iters", "fvp_subsample", "eta_search_steps", "vf_iters", "vf_minibatch"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1")
        if self.value_fit not in ("numpy", "torch"):
            raise ValueError(f"value_fit must be 'numpy' or 'torch', got {self.value_fit!r}")
        if self.kl <= 0 or self.final_tolerance < 1 or self.eta_floor_fraction < 0:
            raise ValueError("need kl > 0, final_tolerance >= 1 and eta_floor_fraction >= 0")
        if not 0 < self.eta_ratio_min < self.eta_ratio_max:
            raise ValueError("need 0 < eta_ratio_min < eta_ratio_max")
        if self.total_steps is not None and self.total_steps < 1:
            raise ValueError("total_steps must be positive")
        for bound in (self.entropy_bound_discrete, self.entropy_bound_continuous):
            if bound != "auto" and (not isinstance(bound, int | float) or bound < 0):
                raise ValueError(f"an entropy bound is a number >= 0 or 'auto', got {bound!r}")

    @property
    def iterations(self) -> int | None:
        """Planned iterations, from `total_steps`."""
        return None if self.total_steps is None else math.ceil(self.total_steps / self.batch_steps)

    def entropy_bound(self, discrete: bool, initial_entropy: float) -> float:
        """beta_H for this action space; "auto" needs `total_steps`."""
        bound = self.entropy_bound_discrete if discrete else self.entropy_bound_continuous
        if bound != "auto":
            return float(bound)
        if self.iterations is None:
            raise ValueError("entropy bound 'auto' is 2 * H_init / iterations: set total_steps")
        return 2.0 * initial_entropy / self.iterations

    def rounds(self, discrete: bool) -> int:
        return self.eta_search_rounds if self.eta_search_rounds is not None else (1 if discrete else 2)

    def omega_min(self, discrete: bool) -> float:
        """The entropy multiplier's lower bound: below 0 the entropy bound also pushes the entropy down."""
        return OMEGA_MIN_EXACT if self.entropy_exact_continuous and not discrete else 0.0

    def dual_start(self, discrete: bool) -> tuple[float, float]:
        eta = self.init_eta if self.init_eta is not None else (1.0 if discrete else 0.5)
        omega = self.init_omega if self.init_omega is not None else (0.5 if discrete else 2.0)
        return eta, omega
