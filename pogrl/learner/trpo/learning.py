"""The TRPO policy step: natural gradient by CG, scaled to the KL bound, backtracking line search."""

from __future__ import annotations

import math
import time

import torch

from pogrl.learner.rollout import RolloutBatch
from pogrl.learner.trpo.config import TRPOConfig
from pogrl.learner.trust_region import FlatPolicy, backtracking_line_search, standardize
from pogrl.learner.trust_region.natural_gradient import evaluate, natural_gradient, trust_problem


def trpo_policy_step(flat: FlatPolicy, batch: RolloutBatch, config: TRPOConfig) -> dict[str, float]:
    """One TRPO step on the policy behind `flat` (in place); returns its diagnostics.

    As the reference (baselines trpo_mpi / copos_mpi with TRPO=True): full step
    w / sqrt(w^T F w / (2 max_kl)), then halve until the surrogate does not decrease and
    KL <= kl_tolerance * max_kl; after `line_search_steps` failures the old parameters stay.
    """
    dist_fn = flat.distribution
    problem = trust_problem(dist_fn, flat.get(), batch.inputs, batch.actions, standardize(batch.advantages))
    started = time.perf_counter()
    nat = natural_gradient(dist_fn, problem, config.cg_iters, config.cg_damping, config.fvp_subsample)
    rejected, steps, search_s = True, 0, 0.0
    shs = 0.5 * torch.dot(nat.w, nat.fvp(nat.w)).item() if nat.fvp is not None else 0.0
    cg_s = time.perf_counter() - started
    if shs > 0 and math.isfinite(shs):
        started = time.perf_counter()
        full_step = nat.w / math.sqrt(shs / config.max_kl)
        result = backtracking_line_search(
            lambda x: evaluate(dist_fn, problem, x)[:2], problem.x0, full_step, problem.surrogate_before,
            config.kl_tolerance * config.max_kl, config.line_search_steps, config.line_search_shrink,
        )
        steps = result.steps
        if result.params is not None:
            flat.set(result.params)
            rejected = False
        search_s = time.perf_counter() - started
    surr, kl, entropy = evaluate(dist_fn, problem, flat.get())
    return {
        "loss/surrogate": surr,
        "policy/kl": kl,
        "policy/entropy": entropy,
        "trust/rejected": float(rejected),
        "trust/line_search_steps": float(steps),
        "time/cg_s": cg_s,
        "time/line_search_s": search_s,
    }
