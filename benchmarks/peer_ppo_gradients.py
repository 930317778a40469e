"""Diagnostic: how much of SB3 PPO's policy gradient survives its global gradient clip.

SB3's PPO adds the policy loss and vf_coef x the value loss and clips the gradient of the sum to
`max_grad_norm` (0.5) over all parameters. When returns are large and unscaled the value loss's
gradient dominates that norm, and the clip shrinks the policy's share of the step with it. This
trains a peer exactly as `peers_sb3.py` does for `--steps`, then, on the last rollout, measures
per minibatch of 64: the policy loss's gradient norm, the value loss's, the norm of their sum,
the clip's scale min(1, max_grad_norm / that norm) and the policy gradient's norm after it, also
as a root mean square per policy parameter beside Adam's eps (1e-5 in SB3): Adam's step shrinks in
proportion once gradients fall below eps. Medians over the minibatches, one JSON line per setting:

    python benchmarks/peer_ppo_gradients.py --task inverted-double-pendulum --steps 16384,98304
"""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import peers_sb3
import torch


@dataclass(frozen=True)
class GradientShare:
    """Medians over one rollout's minibatches."""

    policy_grad_norm: float
    value_grad_norm: float
    total_grad_norm: float
    clip_scale: float
    policy_step_norm: float
    policy_step_rms: float  # per policy parameter: compare with the optimizer's eps
    policy_params: int
    adam_eps: float


def _norm(grads: tuple[torch.Tensor | None, ...]) -> float:
    return float(torch.sqrt(sum(((g**2).sum() for g in grads if g is not None), torch.zeros(()))))


def gradient_share(model: Any, minibatch: int = 64) -> GradientShare:
    """The policy's and the value function's gradient norms on `model`'s rollout buffer (SB3 PPO's losses,
    entropy term left out), and what SB3's clip to `model.max_grad_norm` leaves of the policy's."""
    params = list(model.policy.parameters())
    rows = []
    policy_params = 0
    for batch in model.rollout_buffer.get(minibatch):
        values, log_prob, _ = model.policy.evaluate_actions(batch.observations, batch.actions)
        advantages = (batch.advantages - batch.advantages.mean()) / (batch.advantages.std() + 1e-8)
        ratio = torch.exp(log_prob - batch.old_log_prob)
        clip = model.clip_range(model._current_progress_remaining)
        policy_loss = -torch.min(advantages * ratio, advantages * torch.clamp(ratio, 1 - clip, 1 + clip)).mean()
        value_loss = model.vf_coef * torch.nn.functional.mse_loss(batch.returns, values.flatten())
        policy_grads = torch.autograd.grad(policy_loss, params, allow_unused=True, retain_graph=True)
        policy_params = sum(g.numel() for g in policy_grads if g is not None and bool(g.any()))
        policy = _norm(policy_grads)
        value = _norm(torch.autograd.grad(value_loss, params, allow_unused=True, retain_graph=True))
        total = _norm(torch.autograd.grad(policy_loss + value_loss, params, allow_unused=True))
        scale = min(1.0, model.max_grad_norm / total) if total > 0 else 1.0
        rows.append((policy, value, total, scale, policy * scale))
    medians = [float(m) for m in np.median(np.array(rows), axis=0)]
    return GradientShare(*medians, policy_step_rms=medians[-1] / max(policy_params, 1) ** 0.5,
                         policy_params=policy_params, adam_eps=float(model.policy.optimizer.defaults["eps"]))


def measure(task: str, steps: int, reward_norm: bool, seed: int, envs: int, quick: bool) -> dict[str, Any]:
    """Trains SB3 PPO (standardised input, as `peers_sb3.py --obs-norm`) for `steps`, then measures."""
    tally = peers_sb3.EpisodeTally(None)
    options = peers_sb3.Options(out=Path("unused"), history=4, quick=quick, log_every=10**9, envs=envs,
                                obs_norm=True, reward_norm=reward_norm)
    env = peers_sb3.make_vec_env(task, "partial", 4, options, tally)
    model = peers_sb3.make_model("ppo", task, env, seed, quick)
    model.learn(total_timesteps=steps)
    share = gradient_share(model)
    env.close()
    return {"task": task, "steps": steps, "reward_norm": reward_norm, "seed": seed,
            "return_last40": tally.record()["return_last40"], **asdict(share)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="inverted-double-pendulum")
    parser.add_argument("--steps", default="16384,98304", help="comma-separated training budgets")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--envs", type=int, default=8)
    parser.add_argument("--quick", action="store_true", help="tiny rollouts and networks (smoke tests)")
    args = parser.parse_args(argv)
    if args.task not in peers_sb3.GYM_IDS:
        parser.error(f"unknown task {args.task!r}; one of {sorted(peers_sb3.GYM_IDS)}")
    torch.set_num_threads(1)
    for reward_norm in (False, True):
        for steps in (int(s) for s in args.steps.split(",")):
            print(json.dumps(measure(args.task, steps, reward_norm, args.seed, args.envs, args.quick)), flush=True)


if __name__ == "__main__":
    main()
