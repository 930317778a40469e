"""The vocabulary of learners: what an on-policy algorithm must provide to the shared loop."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np
import torch

from pogrl.learner.replay import ReplayBuffer
from pogrl.learner.rollout import RolloutBatch
from pogrl.learner.views import CriticView, View
from pogrl.policy.history import HistoryLayout
from pogrl.policy.networks import PolicyNet
from pogrl.policy.recurrent_networks import RecurrentPolicyNet
from pogrl.proto import PolicySpec, TrajectoryChunk


class OnPolicyAlgorithm(Protocol):
    """An algorithm that updates on a batch of fresh samples of its current policy.

    The shared loop (`OnPolicyLearner`) collects `batch_steps` samples, computes advantages with
    `values`, `gamma` and `gae_lambda`, calls `update`, then publishes `policy`.
    """

    policy: PolicyNet  # the acting policy; its state_dict is what actors receive
    batch_steps: int
    gamma: float
    gae_lambda: float
    critic_view: CriticView  # "full": `values` and the value fit see the full-view histories

    def values(self, inputs: torch.Tensor) -> torch.Tensor:
        """V(h) for [n, input_dim] histories (of the critic's view), shape [n]."""
        ...

    def update(self, batch: RolloutBatch, generator: torch.Generator) -> dict[str, float]:
        """One iteration's update; returns namespaced diagnostics (loss/..., policy/kl, ...)."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume: networks, optimisers, algorithm state."""
        ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


@runtime_checkable
class SequenceAlgorithm(Protocol):
    """A recurrent on-policy algorithm: it builds its own batches (sequences with initial states)."""

    policy: RecurrentPolicyNet  # the acting policy; its state_dict is what actors receive
    batch_steps: int
    gamma: float
    gae_lambda: float

    def make_batch(
        self,
        chunks: Sequence[TrajectoryChunk],
        layout: HistoryLayout,
        view: View,
        flags: Sequence[np.ndarray] | None = None,
    ) -> Any:
        """A batch whose `size` is its sample count and whose `partial` holds the samples' flags."""
        ...

    def update(self, batch: Any, generator: torch.Generator) -> dict[str, float]: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


class OffPolicySettings(Protocol):
    """What the off-policy loop reads of an off-policy algorithm's config section."""

    @property
    def batch_size(self) -> int: ...  # transitions per update; no update before the replay holds this many

    @property
    def buffer_size(self) -> int: ...  # replay row slots

    @property
    def updates_per_step(self) -> float: ...

    @property
    def learning_starts(self) -> int: ...

    @property
    def iteration_updates(self) -> int: ...  # updates per policy version (weights broadcast, metrics record)

    @property
    def max_ahead_steps(self) -> int: ...  # pacing: the data's most env steps ahead of the updates


class OffPolicyAgent(Protocol):
    """An algorithm that learns from a rolling replay of both views (`OffPolicyLearner` runs it)."""

    config: OffPolicySettings
    policy: torch.nn.Module  # the acting policy; its state_dict is what actors receive
    spec: PolicySpec
    num_updates: int

    def updates_due(self, env_steps: int) -> int:
        """Updates owed at `env_steps` accepted samples beyond those run so far (0 before learning starts)."""
        ...

    def sample(self, buffer: ReplayBuffer, rng: np.random.Generator, p_partial: float) -> Any:
        """A batch from the replay, each sample's view drawn with the share `p_partial` of partial views."""
        ...

    def update(self, batch: Any) -> dict[str, float]: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...
