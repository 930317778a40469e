"""Compatible policy search (COPOS; Pajarinen et al. 2019), as in the lab's reference code."""

from typing import TYPE_CHECKING

from pogrl.learner.copos.config import COPOSConfig
from pogrl.learner.lazy import lazy_exports

if TYPE_CHECKING:
    from pogrl.learner.copos.agent import COPOS
    from pogrl.learner.copos.learning import copos_policy_step
    from pogrl.learner.copos.networks import (
        CompatiblePolicy,
        DiscreteCompatible,
        GaussianCompatible,
        compatible_policy,
    )

__all__ = [
    "COPOS",
    "COPOSConfig",
    "CompatiblePolicy",
    "DiscreteCompatible",
    "GaussianCompatible",
    "compatible_policy",
    "copos_policy_step",
]

__getattr__ = lazy_exports(__name__, {
    "COPOS": "pogrl.learner.copos.agent",
    "copos_policy_step": "pogrl.learner.copos.learning",
    "CompatiblePolicy": "pogrl.learner.copos.networks",
    "DiscreteCompatible": "pogrl.learner.copos.networks",
    "GaussianCompatible": "pogrl.learner.copos.networks",
    "compatible_policy": "pogrl.learner.copos.networks",
})
