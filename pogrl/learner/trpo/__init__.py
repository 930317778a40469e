"""Trust region policy optimisation (Schulman et al. 2015), as in the lab's reference code."""

from pogrl.learner.trpo.agent import TRPO
from pogrl.learner.trpo.config import TRPOConfig
from pogrl.learner.trpo.learning import trpo_policy_step

__all__ = ["TRPO", "TRPOConfig", "trpo_policy_step"]
