"""One COPOS policy step (Pajarinen et al. 2019), following the lab's copos_mpi.

1. natural gradient w = F^-1 g on the compatible parameters [beta, theta] (CG, damped, subsampled);
2. split w into w_theta (log-linear last layer) and w_beta (hidden layers);
3. minimise the dual over (eta, omega) with SLSQP (eta floored, see COPOSConfig.eta_floor_fraction;
   omega >= 0, or >= -100 with entropy_exact_continuous on a Gaussian policy, as the reference);
4. per round (1 discrete, 2 Gaussian): line search on eta, then re-fit omega with eta held (the
   line search also refuses entropies below H_old - beta_h unless entropy_in_line_search is off or
   the entropy target is exact);
5. theta = (eta theta_old + w_theta) / (eta + omega), beta = beta_old + w_beta / eta.

Acceptance (the reference applies step 5 unchecked, even after a rejected line search): the final
step is kept if its KL <= final_tolerance * eps and its entropy >= H_old - final_tolerance *
beta_h; otherwise the line search's step (KL < eps) if it meets the same entropy test; otherwise
the old parameters stay and the step counts as rejected.
"""

from __future__ import annotations

import math
import time
from functools import partial

import torch

from pogrl.learner.copos.config import COPOSConfig
from pogrl.learner.copos.dual import solve_dual
from pogrl.learner.copos.line_search import eta_search
from pogrl.learner.copos.natural_gradient import discrete_dual_fn, gaussian_dual_fn
from pogrl.learner.copos.networks import DiscreteCompatible, GaussianCompatible
from pogrl.learner.rollout import RolloutBatch
from pogrl.learner.trust_region import standardize
from pogrl.learner.trust_region.natural_gradient import evaluate, natural_gradient, trust_problem


def copos_policy_step(comp: DiscreteCompatible | GaussianCompatible, batch: RolloutBatch, config: COPOSConfig,
                      beta_h: float) -> dict[str, float]:
    """One COPOS step on the policy behind `comp` (in place); returns its diagnostics."""
    discrete = isinstance(comp, DiscreteCompatible)
    dist_fn = comp.distribution
    problem = trust_problem(dist_fn, comp.get(), batch.inputs, batch.actions, standardize(batch.advantages))
    eps, with_omega = config.kl, beta_h != 0
    timings = {"time/cg_s": 0.0, "time/dual_s": 0.0, "time/line_search_s": 0.0}

    def judge(x: torch.Tensor) -> tuple[float, float, float]:
        return evaluate(dist_fn, problem, x) if comp.valid(x) else (math.nan, math.nan, math.nan)

    def finish(x: torch.Tensor | None, eta: float, omega: float, steps: int) -> dict[str, float]:
        if x is not None:
            comp.set(x)
        surr, kl, entropy = evaluate(dist_fn, problem, comp.get())
        return {"loss/surrogate": surr, "policy/kl": kl, "policy/entropy": entropy, "policy/eta": eta,
                "policy/omega": omega, "trust/rejected": float(x is None), "trust/line_search_steps": float(steps),
                **timings}

    started = time.perf_counter()
    nat = natural_gradient(dist_fn, problem, config.cg_iters, config.cg_damping, config.fvp_subsample)
    timings["time/cg_s"] = time.perf_counter() - started
    start = config.dual_start(discrete)
    if nat.zero:
        return finish(None, math.nan, math.nan, 0)

    started = time.perf_counter()
    if isinstance(comp, DiscreteCompatible):
        dual, eta_floor = discrete_dual_fn(comp, problem, nat.w, eps, beta_h)
    else:
        dual, eta_floor = gaussian_dual_fn(comp, problem, nat.w, eps, beta_h)
    assert nat.fvp is not None
    shs = 0.5 * torch.dot(nat.w, nat.fvp(nat.w)).item()  # quadratic KL of the plain step w, times eps / eta^2
    if math.isfinite(shs) and shs > 0:
        eta_floor = max(eta_floor, config.eta_floor_fraction * math.sqrt(shs / eps))
    omega_min = config.omega_min(discrete)
    eta, omega = solve_dual(dual, start, eta_floor, with_omega=with_omega, omega_min=omega_min)
    timings["time/dual_s"] += time.perf_counter() - started

    w_theta, w_beta = comp.split(nat.w)
    theta0, beta0 = comp.split(problem.x0)

    def params_for(eta: float, omega: float) -> torch.Tensor:
        return comp.join((eta * theta0 + w_theta) / (eta + omega), beta0 + w_beta / eta)

    # with an exact entropy target the line search judges the KL only, as the reference does
    entropy_floor_in_search = config.entropy_in_line_search and beta_h > 0 and omega_min >= 0

    def search_judge(x: torch.Tensor) -> tuple[float, float]:
        surr, kl, entropy = judge(x)
        if entropy_floor_in_search and entropy < problem.old_entropy - beta_h:
            return surr, math.inf  # an entropy violation: a larger eta (a smaller step) is needed
        return surr, kl

    searched: tuple[torch.Tensor, float, float] | None = None
    steps = 0
    for _ in range(config.rounds(discrete)):
        started = time.perf_counter()
        search = eta_search(search_judge, partial(params_for, omega=omega), eta, eps,
                            config.eta_search_steps, config.eta_ratio_min, config.eta_ratio_max)
        steps += search.steps
        if search.params is not None:
            searched = (search.params, search.eta, omega)
        timings["time/line_search_s"] += time.perf_counter() - started
        started = time.perf_counter()
        eta, omega = solve_dual(dual, (search.eta, start[1]), eta_floor, fixed_eta=search.eta, with_omega=with_omega,
                                omega_min=omega_min)
        timings["time/dual_s"] += time.perf_counter() - started

    tolerance = config.final_tolerance

    def acceptable(x: torch.Tensor) -> bool:
        surr, kl, entropy = judge(x)
        entropy_ok = beta_h <= 0 or entropy >= problem.old_entropy - tolerance * beta_h
        return math.isfinite(surr) and math.isfinite(kl) and kl <= tolerance * eps and entropy_ok

    final = params_for(eta, omega)
    if comp.valid(final) and acceptable(final):
        return finish(final, eta, omega, steps)
    if searched is not None and acceptable(searched[0]):
        return finish(*searched, steps)
    return finish(None, eta, omega, steps)
