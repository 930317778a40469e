"""Known batches for the learner-group tests, and one rank's process (`python -m tests.learner.group_cases`).

A rank builds PPO and SAC (rank 1 from another seed: the group's broadcast must make it rank 0's),
joins a gloo group on 127.0.0.1, updates on its half of each batch and saves its final parameters.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import torch

from pogrl.learner.group import GroupSpec, LearnerGroup
from pogrl.learner.ppo import PPO, PPOConfig
from pogrl.learner.replay import ReplayBatch
from pogrl.learner.rollout import RolloutBatch
from pogrl.learner.sac import SAC, SACConfig
from pogrl.policy.history import HistoryLayout

N = 16  # samples of each known batch; each of two ranks takes one half
UPDATES = 3
PPO_LAYOUT = HistoryLayout(obs_dim=3, action_dim=2, discrete=True, length=2)
PPO_CONFIG = PPOConfig(batch_steps=N, minibatches=1, epochs=2, hidden=(8,), normalize_advantages=False)
SAC_LAYOUT = HistoryLayout(obs_dim=2, action_dim=2, discrete=False, length=1)
SAC_CONFIG = SACConfig(hidden=(8,), batch_size=N, learning_starts=0, tau=0.1)
LOW, HIGH = np.array([-1.0, -2.0]), np.array([1.0, 1.0])


def ppo_batch() -> RolloutBatch:
    g = torch.Generator().manual_seed(11)
    inputs = torch.randn(N, PPO_LAYOUT.input_dim, generator=g)
    return RolloutBatch(inputs=inputs, actions=torch.randint(0, 2, (N,), generator=g),
                        log_probs=torch.full((N,), -0.7) + 0.1 * torch.randn(N, generator=g),
                        advantages=torch.randn(N, generator=g), returns=torch.randn(N, generator=g),
                        values=torch.zeros(N), partial=torch.zeros(N, dtype=torch.bool))


def sac_batch() -> ReplayBatch:
    g = torch.Generator().manual_seed(12)
    inputs = torch.randn(N, SAC_LAYOUT.input_dim, generator=g)
    next_inputs = torch.randn(N, SAC_LAYOUT.input_dim, generator=g)
    return ReplayBatch(inputs, torch.rand(N, 2, generator=g) * 2 - 1, torch.randn(N, generator=g), next_inputs,
                       (torch.arange(N) % 3 == 0).float(), torch.zeros(N, dtype=torch.bool), inputs, next_inputs)


def sac_noise(update: int) -> torch.Tensor:
    """The update's [2N, action_dim] noise: rows :N for pi(s), N: for pi(s'), one row per sample."""
    return torch.randn(2 * N, SAC_LAYOUT.action_dim, generator=torch.Generator().manual_seed(100 + update))


def half(rank: int, world: int) -> torch.Tensor:
    share = N // world
    return torch.arange(rank * share, (rank + 1) * share)


def ppo_params(rows: torch.Tensor, seed: int, group: LearnerGroup | None = None) -> torch.Tensor:
    """PPO's flat parameters after UPDATES updates on the batch's `rows` (in a group: averaged with the others)."""
    torch.manual_seed(seed)
    ppo = PPO(PPO_LAYOUT, PPO_CONFIG)
    if group is not None:
        group.broadcast_state(ppo)
        ppo.grad_hook = group.average_gradients
    batch = ppo_batch().subset(rows)
    generator = torch.Generator().manual_seed(5)
    for _ in range(UPDATES):
        ppo.update(batch, generator)
    return torch.nn.utils.parameters_to_vector(ppo.model.parameters()).detach()


def sac_params(rows: torch.Tensor, seed: int, group: LearnerGroup | None = None) -> torch.Tensor:
    """SAC's flat parameters (policy, critics, targets, log_alpha) after UPDATES updates on `rows`, each sample
    with the same noise however the batch is split."""
    torch.manual_seed(seed)
    sac = SAC(SAC_LAYOUT, SAC_CONFIG, LOW, HIGH, seed=seed)
    if group is not None:
        group.broadcast_state(sac)
        sac.grad_hook = group.average_gradients
    full = sac_batch()
    batch = ReplayBatch(*(t[rows] for t in full))
    for update in range(UPDATES):
        noise = sac_noise(update)
        sac.draw_noise = lambda n, noise=noise: torch.cat([noise[rows], noise[N + rows]])  # type: ignore[method-assign]
        sac.update(batch)
    modules = [sac.policy, sac.critic, sac.critic_target]
    flat = [torch.nn.utils.parameters_to_vector(m.parameters()) for m in modules]
    return torch.cat([*flat, sac.log_alpha]).detach()


def main(rank: int, world: int, port: int, out: Path) -> None:
    torch.set_num_threads(1)
    group = LearnerGroup(GroupSpec(rank=rank, world=world, port=port), timeout_s=60)
    try:
        rows = half(rank, world)
        seed = rank  # rank 1 starts elsewhere: only the broadcast makes it rank 0's
        torch.save({"ppo": ppo_params(rows, seed, group), "sac": sac_params(rows, seed, group)}, out)
    finally:
        group.close()


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), Path(sys.argv[4]))
