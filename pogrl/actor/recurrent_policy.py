"""The acting policy of a recurrent learner: per-environment LSTM state, reset at episode starts."""

from __future__ import annotations

import numpy as np
import torch

from pogrl.learner.networks import load_tensors
from pogrl.learner.ppo_lstm.networks import RecurrentPolicyNet
from pogrl.proto import PolicyWeights


class RecurrentActingPolicy:
    def __init__(self, weights: PolicyWeights, seed: int) -> None:
        self.version = weights.version
        self.net = RecurrentPolicyNet(weights.spec)
        load_tensors(self.net, weights.tensors)
        self.net.eval()
        self.generator = torch.Generator().manual_seed(seed)
        self._h: torch.Tensor | None = None
        self._c: torch.Tensor | None = None

    @property
    def discrete(self) -> bool:
        return self.net.spec.kind == "categorical"

    def _ensure(self, n: int) -> tuple[torch.Tensor, torch.Tensor]:
        if self._h is None or self._c is None or len(self._h) != n:
            self._h, self._c = self.net.initial_state(n)
        return self._h, self._c

    def reset(self, starts: np.ndarray) -> None:
        """Zero the state of the environments whose next step starts an episode."""
        if self._h is not None and self._c is not None:
            mask = torch.from_numpy(np.asarray(starts, dtype=bool))
            self._h[mask] = 0.0
            self._c[mask] = 0.0

    def state_rows(self, n: int) -> np.ndarray:
        """[n, 2, hidden]: each environment's (h, c) before its next action."""
        h, c = self._ensure(n)
        return torch.stack([h, c], dim=1).numpy().copy()

    def adopt(self, other: object) -> None:
        """Carry the LSTM state of the policy this one replaces (a new version mid-episode)."""
        if isinstance(other, RecurrentActingPolicy) and other._h is not None and other._c is not None:
            self._h, self._c = other._h.clone(), other._c.clone()

    @torch.no_grad()
    def act(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One step for [n, frame_dim] newest frames; advances the state."""
        h, c = self._ensure(len(frames))
        features, (self._h, self._c) = self.net.features(torch.from_numpy(frames).unsqueeze(1), (h, c))
        dist = self.net.distribution(features.squeeze(1))
        if self.discrete:
            actions = torch.multinomial(dist.probs, 1, generator=self.generator).squeeze(-1)  # type: ignore[attr-defined]
        else:
            noise = torch.randn(dist.mean.shape, generator=self.generator)
            actions = dist.mean + noise * dist.stddev
        return actions.numpy(), dist.log_prob(actions).numpy().astype(np.float32)
