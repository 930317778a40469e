"""Soft actor-critic over the history input: twin Q with targets, learned temperature.

One `update(batch)` is one gradient step of the critics, the policy and the temperature, taken
together as in Algorithm 1 of the SAC paper (Haarnoja et al. 2018): all three losses use the
pre-step networks and alpha, one backward pass gives every gradient (the losses touch disjoint
parameters: the actor loss reads detached critic weights, the target is computed without
gradients), the temperature gradient is written in closed form, and one fused Adam call steps
everything. Then the targets move by polyak averaging. (SB3 steps the critics before computing the
actor loss; the difference is one step of critic lag in the actor's gradient.) The twin critics are
one fused module (`QEnsemble`); Q(s, a) and Q(s, pi(s)) share the histories' first-layer features; the
diagnostics leave the graph in one call. `matmul_dtype="bfloat16"` runs the forward passes under a
bfloat16 autocast (the backward follows it); the default keeps float32 throughout.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
import torch

from pogrl.learner.replay import ReplayBatch, ReplayBuffer, ReplayMode
from pogrl.learner.sac.config import SACConfig
from pogrl.learner.sac.learning import actor_loss, critic_loss, critic_target, polyak_update, temperature_grad
from pogrl.learner.sac.networks import QEnsemble, policy_spec, squashed_policy
from pogrl.policy.history import HistoryLayout
from pogrl.proto import PolicySpec

DIAGNOSTICS = ("loss/critic", "loss/actor", "loss/alpha", "sac/alpha", "sac/q_mean", "sac/entropy")


class Losses(NamedTuple):
    critic: torch.Tensor  # critic_loss, scalar
    actor: torch.Tensor  # actor_loss, scalar
    q: torch.Tensor  # Q(s, a) of the batch's actions, [members, n]
    log_probs: torch.Tensor  # log pi(a|s) of the reparameterised actions, [n]


def _adam(params: list[torch.Tensor], lr: float) -> torch.optim.Adam:
    try:  # the fused CPU kernel: one call per step for all tensors
        return torch.optim.Adam(params, lr=lr, fused=True)
    except (RuntimeError, ValueError):  # pragma: no cover - builds without the fused kernel
        return torch.optim.Adam(params, lr=lr, foreach=True)


class SAC:
    """SAC for continuous actions; `policy` is the acting network actors rebuild from `spec`.

    `action_low`/`action_high` are the environment's bounds (default -1/1): the policy's squash maps
    onto them, so the actor's clipping never bites. `seed` seeds the update's action noise.
    """

    def __init__(
        self,
        layout: HistoryLayout,
        config: SACConfig,
        action_low: np.ndarray | None = None,
        action_high: np.ndarray | None = None,
        seed: int = 0,
    ) -> None:
        self.layout = layout
        self.config = config
        self.spec: PolicySpec = policy_spec(layout, config)  # raises ValueError for a discrete layout
        self.policy = squashed_policy(self.spec, action_low, action_high)
        a = layout.action_dim
        self.critic = QEnsemble(layout.input_dim, a, config.hidden, config.activation)
        self.critic_target = QEnsemble(layout.input_dim, a, config.hidden, config.activation)
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.critic_target.requires_grad_(False)
        self.log_alpha = torch.full((1,), math.log(config.init_alpha), requires_grad=True)
        self.target_entropy = -float(a) if config.target_entropy is None else float(config.target_entropy)
        # one Adam for all three (same learning rate; Adam is per-parameter, so this is three Adams in one call)
        self.optimizer = _adam([*self.policy.parameters(), *self.critic.parameters(), self.log_alpha], config.lr)
        self._seed = seed
        self.generator = torch.Generator().manual_seed(seed)
        self.num_updates = 0
        self._online = self.critic.params()
        self._target = self.critic_target.params()
        self._frozen = [t.detach() for t in self._online]  # share storage: always the current weights
        self._noise = torch.empty(0)
        self.grad_hook: Callable[[torch.optim.Optimizer], None] | None = None  # between backward and step

    def to(self, device: torch.device | str) -> SAC:
        """Move networks, targets, temperature, optimiser state and noise generator to `device` (in place).

        The parameters keep their identity (the optimiser and the fused target lists still hold them);
        the noise generator restarts from this SAC's seed on the new device (a CPU run is unchanged:
        moving to the device it is on is a no-op).
        """
        device = torch.device(device)
        if self.log_alpha.device == device:
            return self
        held = [p for group in self.optimizer.param_groups for p in group["params"]]
        for module in (self.policy, self.critic, self.critic_target):
            module.to(device)
        self.log_alpha.data = self.log_alpha.data.to(device)
        moved = [*self.policy.parameters(), *self.critic.parameters(), self.log_alpha]
        if len(held) != len(moved) or any(a is not b for a, b in zip(held, moved, strict=False)):
            raise RuntimeError(f"moving SAC to {device} replaced its parameters")  # pragma: no cover
        for state in self.optimizer.state.values():  # moments and (fused Adam) step counts live with the params
            for name, value in state.items():
                if isinstance(value, torch.Tensor):
                    state[name] = value.to(device)
        self._frozen = [t.detach() for t in self._online]
        self.generator = torch.Generator(device).manual_seed(self._seed)
        self._noise = torch.empty(0, device=device)
        return self

    @property
    def alpha(self) -> float:
        return float(self.log_alpha.detach().exp())

    def updates_due(self, env_steps: int) -> int:
        """Updates to run now so that `updates_per_step` per environment step after `learning_starts`."""
        if env_steps <= self.config.learning_starts:
            return 0
        target = math.floor((env_steps - self.config.learning_starts) * self.config.updates_per_step)
        return max(0, target - self.num_updates)

    def sample(self, buffer: ReplayBuffer, rng: np.random.Generator, p_partial: float) -> ReplayBatch:
        """A batch in the configured replay mode, with full-view critic histories if the critic is asymmetric."""
        critic_mode: ReplayMode | None = "full" if self.config.critic_view == "full" else None
        return buffer.sample(self.config.batch_size, rng, p_partial, self.config.replay_mode, critic_mode)

    def draw_noise(self, n: int) -> torch.Tensor:
        """[2n, action_dim] standard normals: rows :n for pi(s), rows n: for pi(s') (in that order)."""
        shape = (2 * n, self.layout.action_dim)
        if self._noise.shape != shape:
            self._noise = torch.empty(shape, device=self._noise.device)
        return self._noise.normal_(generator=self.generator)

    def update(self, batch: ReplayBatch) -> dict[str, float]:
        """One gradient step of critics, policy and temperature; returns the diagnostics named in DIAGNOSTICS."""
        noise = self.draw_noise(len(batch))
        alpha = self.log_alpha.detach().exp()
        losses = self._losses_and_grads(batch, noise, alpha)
        self.log_alpha.grad = temperature_grad(losses.log_probs, self.target_entropy)
        if self.grad_hook is not None:
            self.grad_hook(self.optimizer)
        self.optimizer.step()
        self.num_updates += 1
        if self.num_updates % self.config.target_update_interval == 0:
            polyak_update(self._target, self._online, self.config.tau)
        with torch.no_grad():
            mean_log_prob = losses.log_probs.mean()
            loss_alpha = -alpha[0].log() * (mean_log_prob + self.target_entropy)  # at the pre-step log_alpha
            values = torch.stack([losses.critic, losses.actor, loss_alpha, alpha[0], losses.q.mean(),
                                  -mean_log_prob]).tolist()
        return dict(zip(DIAGNOSTICS, values, strict=True))

    def _losses_and_grads(self, batch: ReplayBatch, noise: torch.Tensor, alpha: torch.Tensor) -> Losses:
        """The losses of `learning`, and their gradients in `.grad` by one backward pass."""
        with torch.autocast(self.log_alpha.device.type, torch.bfloat16, enabled=self.config.matmul_dtype == "bfloat16"):
            losses = self._losses(batch, noise, alpha)
        self.optimizer.zero_grad(set_to_none=True)  # backward then hands its gradient tensors over: no fill, no add
        (losses.critic + losses.actor).backward()  # disjoint parameters: one backward pass serves both losses
        return Losses(losses.critic.detach(), losses.actor.detach(), losses.q.detach(), losses.log_probs.detach())

    def _losses(self, batch: ReplayBatch, noise: torch.Tensor, alpha: torch.Tensor) -> Losses:
        """The forward passes: the critic target, both losses and what the diagnostics read."""
        n = len(batch)
        target = critic_target(self.policy, self.critic_target, batch.next_inputs, batch.critic_next_inputs,
                               batch.rewards, batch.terminated, alpha, self.config.gamma, noise[n:])
        features = self.critic.features(batch.critic_inputs)  # the histories' share, read by both Q evaluations
        q = self.critic.head(features, batch.actions, self._online)
        pi_actions, pi_log_probs = self.policy.squashed_sample(batch.inputs, noise[:n])
        q_pi = self.critic.head(features.detach(), pi_actions, self._frozen)  # no gradient to the critics
        return Losses(critic_loss(q, target), actor_loss(pi_log_probs, q_pi, alpha), q, pi_log_probs)

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume: networks, targets, optimisers, log_alpha, counters, noise state."""
        return {
            "policy": self.policy.state_dict(),
            "critic": self.critic.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "log_alpha": self.log_alpha.detach().clone(),
            "optimizer": self.optimizer.state_dict(),
            "num_updates": self.num_updates,
            "generator": self.generator.get_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.policy.load_state_dict(state["policy"])
        self.critic.load_state_dict(state["critic"])
        self.critic_target.load_state_dict(state["critic_target"])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.optimizer.load_state_dict(copy.deepcopy(state["optimizer"]))  # torch would alias its tensors
        self.num_updates = int(state["num_updates"])
        self.generator.set_state(state["generator"])
