"""Compatible policy search (COPOS; Pajarinen et al. 2019), as in the lab's reference code."""

from pogrl.learner.copos.agent import COPOS
from pogrl.learner.copos.config import COPOSConfig
from pogrl.learner.copos.learning import copos_policy_step
from pogrl.learner.copos.networks import CompatiblePolicy, DiscreteCompatible, GaussianCompatible, compatible_policy

__all__ = [
    "COPOS",
    "COPOSConfig",
    "CompatiblePolicy",
    "DiscreteCompatible",
    "GaussianCompatible",
    "compatible_policy",
    "copos_policy_step",
]
