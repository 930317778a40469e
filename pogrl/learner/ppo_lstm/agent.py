"""PPO-LSTM for the shared on-policy loop: it builds its own sequence batches."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch

from pogrl.actor.history import HistoryLayout
from pogrl.learner.ppo_lstm.batch import SequenceBatch, make_sequence_batch
from pogrl.learner.ppo_lstm.config import PPOLSTMConfig
from pogrl.learner.ppo_lstm.learning import ppo_lstm_update
from pogrl.learner.ppo_lstm.networks import RecurrentActorCritic
from pogrl.learner.views import View
from pogrl.proto import PolicySpec, TrajectoryChunk


class PPOLSTM:
    def __init__(self, layout: HistoryLayout, config: PPOLSTMConfig) -> None:
        if layout.length != 1:
            raise ValueError(f"PPO-LSTM reads one frame per step (history length 1), got {layout.length}")
        self.config = config
        spec = PolicySpec(kind="categorical" if layout.discrete else "gaussian", input_dim=layout.frame_dim,
                          action_dim=layout.action_dim, hidden=[], activation="tanh", lstm_hidden=config.lstm_hidden,
                          critic_full=config.critic_view == "full")
        self.model = RecurrentActorCritic(spec)
        self.policy = self.model.policy
        self.optimizer = torch.optim.Adam(self.model.parameters(), lr=config.lr, eps=1e-5)
        self.batch_steps = config.batch_steps
        self.gamma = config.gamma
        self.gae_lambda = config.gae_lambda

    def make_batch(
        self,
        chunks: Sequence[TrajectoryChunk],
        layout: HistoryLayout,
        view: View,
        flags: Sequence[np.ndarray] | None = None,
    ) -> SequenceBatch:
        return make_sequence_batch(chunks, layout, view, self.model, self.gamma, self.gae_lambda, flags)

    def update(self, batch: SequenceBatch, generator: torch.Generator) -> dict[str, float]:
        return ppo_lstm_update(self.model, self.optimizer, batch, self.config, generator)

    def state_dict(self) -> dict[str, Any]:
        return {"model": self.model.state_dict(), "optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.model.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])
