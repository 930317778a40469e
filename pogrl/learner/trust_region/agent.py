"""What COPOS and TRPO share as agents: networks, the value fit after the policy step, counters, state."""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from typing import Any, Literal, Protocol

import torch

from pogrl.learner.normalizer import InputStatistics
from pogrl.learner.rollout import RolloutBatch
from pogrl.learner.trust_region.networks import PolicyAndValue
from pogrl.learner.trust_region.value import fit_value
from pogrl.learner.views import CriticView
from pogrl.policy.history import HistoryLayout


class TrustRegionSettings(Protocol):
    """The fields COPOSConfig and TRPOConfig share (read-only: both are frozen dataclasses)."""

    @property
    def batch_steps(self) -> int: ...

    @property
    def gamma(self) -> float: ...

    @property
    def gae_lambda(self) -> float: ...

    @property
    def hidden(self) -> tuple[int, ...]: ...

    @property
    def activation(self) -> Literal["tanh", "relu"]: ...

    @property
    def obs_norm(self) -> bool: ...

    @property
    def critic_view(self) -> CriticView: ...

    @property
    def vf_iters(self) -> int: ...

    @property
    def vf_lr(self) -> float: ...

    @property
    def vf_minibatch(self) -> int: ...

    @property
    def value_fit(self) -> Literal["numpy", "torch"]: ...


class TrustRegionAgent(ABC):
    """Subclasses supply `policy_step` (and extra state); the value network is fitted afterwards.

    With `obs_norm` (the lab's baselines obfilter) the input statistics are updated from each batch
    before the policy step, and policy and value networks both see standardised inputs (the value
    network's own statistics: with an asymmetric critic its inputs are the full-view histories).
    """

    def __init__(self, layout: HistoryLayout, settings: TrustRegionSettings) -> None:
        self.settings = settings
        self.model = PolicyAndValue(layout, settings.hidden, settings.activation, settings.obs_norm)
        self.input_stats = InputStatistics(layout.input_dim) if settings.obs_norm else None
        self.critic_view = settings.critic_view
        self.policy = self.model.policy
        self.value = self.model.value
        self.value_optimizer = torch.optim.Adam(self.value.parameters(), lr=settings.vf_lr)
        self.batch_steps = settings.batch_steps
        self.gamma = settings.gamma
        self.gae_lambda = settings.gae_lambda
        self.rejected_steps = 0

    @abstractmethod
    def policy_step(self, batch: RolloutBatch) -> dict[str, float]:
        """The trust-region step of the policy; its diagnostics include `trust/rejected`."""

    def extra_state(self) -> dict[str, Any]:
        return {}

    def load_extra_state(self, state: dict[str, Any]) -> None:
        """Restore what `extra_state` saved (nothing, unless a subclass saves more)."""
        return None

    def values(self, inputs: torch.Tensor) -> torch.Tensor:
        return self.value(inputs if self.input_stats is None else self.input_stats.value_inputs(inputs))

    def update(self, batch: RolloutBatch, generator: torch.Generator) -> dict[str, float]:
        if self.input_stats is not None:
            self.input_stats.update(batch.inputs, batch.value_inputs, self.policy)
        info = self.policy_step(batch)
        self.rejected_steps += int(info["trust/rejected"])
        started = time.perf_counter()
        value_inputs = batch.value_inputs
        if self.input_stats is not None:
            value_inputs = self.input_stats.value_inputs(value_inputs)
        info["loss/value"] = fit_value(self.value, self.value_optimizer, value_inputs, batch.returns,
                                       self.settings.vf_iters, self.settings.vf_minibatch, generator,
                                       use_numpy=self.settings.value_fit == "numpy")
        info["time/value_s"] = time.perf_counter() - started
        info["trust/rejected_total"] = float(self.rejected_steps)
        return info

    def state_dict(self) -> dict[str, Any]:
        stats = {} if self.input_stats is None else self.input_stats.state_dict()
        return {"model": self.model.state_dict(), "value_optimizer": self.value_optimizer.state_dict(),
                "rejected_steps": self.rejected_steps, **stats, **self.extra_state()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.model.load_state_dict(state["model"])
        self.value_optimizer.load_state_dict(state["value_optimizer"])
        self.rejected_steps = int(state["rejected_steps"])
        if self.input_stats is not None:
            self.input_stats.load_state_dict(state)
        self.load_extra_state(state)
