"""The acting policy: the newest weights, batched inference, no training state."""

from __future__ import annotations

import numpy as np
import torch

from pogrl.actor.recurrent_policy import RecurrentActingPolicy
from pogrl.learner.networks import PolicyNet, load_tensors
from pogrl.proto import PolicyWeights


class ActingPolicy:
    def __init__(self, weights: PolicyWeights, seed: int) -> None:
        self.version = weights.version
        self.net = PolicyNet(weights.spec)
        load_tensors(self.net, weights.tensors)
        self.net.eval()
        self.generator = torch.Generator().manual_seed(seed)

    @property
    def discrete(self) -> bool:
        return self.net.spec.kind == "categorical"

    def reset(self, starts: np.ndarray) -> None:
        """Feed-forward: nothing to reset (the history window carries the memory)."""

    def state_rows(self, n: int) -> np.ndarray | None:
        return None

    def adopt(self, other: object) -> None:
        """Feed-forward: no state to carry over."""

    @torch.no_grad()
    def act(self, inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sampled actions ([n] int64 or [n, a] float32, unclipped) and their log-probabilities."""
        if self.net.spec.kind == "squashed_gaussian":  # tanh-squashed: already inside the bounds the net carries
            noise = torch.randn((len(inputs), self.net.spec.action_dim), generator=self.generator)
            squashed, log_prob = self.net.squashed_sample(torch.from_numpy(inputs), noise)
            return squashed.numpy(), log_prob.numpy().astype(np.float32)
        dist = self.net.distribution(torch.from_numpy(inputs))
        if self.discrete:
            probs = dist.probs  # type: ignore[attr-defined]
            actions = torch.multinomial(probs, 1, generator=self.generator).squeeze(-1)
        else:
            mean = dist.mean
            noise = torch.randn(mean.shape, generator=self.generator)
            actions = mean + noise * dist.stddev
        return actions.numpy(), dist.log_prob(actions).numpy().astype(np.float32)


AnyActingPolicy = ActingPolicy | RecurrentActingPolicy


def make_acting_policy(weights: PolicyWeights, seed: int) -> AnyActingPolicy:
    """The acting policy the weights describe (recurrent when spec.lstm_hidden > 0)."""
    if weights.spec.lstm_hidden > 0:
        return RecurrentActingPolicy(weights, seed)
    return ActingPolicy(weights, seed)
