"""PPO-LSTM in the algorithm registry."""

from __future__ import annotations

from typing import Any

from pogrl.learner.ppo_lstm.config import PPOLSTMConfig
from pogrl.learner.registry import AgentContext, AlgorithmBuilder, single_learner
from pogrl.policy.history import HistoryLayout
from pogrl.proto import PolicySpec


def ppo_lstm_policy_spec(config: PPOLSTMConfig, layout: HistoryLayout) -> PolicySpec:
    return PolicySpec(kind="categorical" if layout.discrete else "gaussian", input_dim=layout.frame_dim,
                      action_dim=layout.action_dim, hidden=[], activation="tanh", lstm_hidden=config.lstm_hidden,
                      critic_full=config.critic_view == "full", obs_norm=config.obs_norm)


def _build(config: PPOLSTMConfig, context: AgentContext) -> Any:
    from pogrl.learner.ppo_lstm.agent import PPOLSTM  # torch: only the learner builds an agent

    return PPOLSTM(context.layout, config)


BUILDER = AlgorithmBuilder(name="ppo-lstm", section="ppo_lstm", config=PPOLSTMConfig, family="on-policy",
                           policy_spec=ppo_lstm_policy_spec, build=_build, recurrent=True,
                           constraints=(single_learner("ppo-lstm", "its sequence update has no gradient all-reduce"),),
                           preload=("pogrl.learner.ppo_lstm.agent",),
                           summary="PPO with an LSTM policy over the newest frame (the paper's recurrent baseline)")
