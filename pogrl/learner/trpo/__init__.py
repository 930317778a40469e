"""Trust region policy optimisation (Schulman et al. 2015), as in the lab's reference code."""

from typing import TYPE_CHECKING

from pogrl.learner.lazy import lazy_exports
from pogrl.learner.trpo.config import TRPOConfig

if TYPE_CHECKING:
    from pogrl.learner.trpo.agent import TRPO
    from pogrl.learner.trpo.learning import trpo_policy_step

__all__ = ["TRPO", "TRPOConfig", "trpo_policy_step"]

__getattr__ = lazy_exports(__name__, {
    "TRPO": "pogrl.learner.trpo.agent",
    "trpo_policy_step": "pogrl.learner.trpo.learning",
})
