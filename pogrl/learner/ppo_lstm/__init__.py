"""PPO with an LSTM policy: the paper's recurrent baseline."""

from typing import TYPE_CHECKING

from pogrl.learner.lazy import lazy_exports
from pogrl.learner.ppo_lstm.config import PPOLSTMConfig

if TYPE_CHECKING:
    from pogrl.learner.ppo_lstm.agent import PPOLSTM
    from pogrl.learner.ppo_lstm.batch import SequenceBatch, make_sequence_batch
    from pogrl.policy.recurrent_networks import RecurrentActorCritic, RecurrentPolicyNet

__all__ = ["PPOLSTM", "PPOLSTMConfig", "RecurrentActorCritic", "RecurrentPolicyNet", "SequenceBatch",
           "make_sequence_batch"]

__getattr__ = lazy_exports(__name__, {
    "PPOLSTM": "pogrl.learner.ppo_lstm.agent",
    "SequenceBatch": "pogrl.learner.ppo_lstm.batch",
    "make_sequence_batch": "pogrl.learner.ppo_lstm.batch",
    "RecurrentActorCritic": "pogrl.policy.recurrent_networks",
    "RecurrentPolicyNet": "pogrl.policy.recurrent_networks",
})
