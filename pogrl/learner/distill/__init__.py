"""Teacher-student distillation with privileged information: a full-view teacher, a partial-view student."""

from typing import TYPE_CHECKING

from pogrl.learner.distill.config import DistillConfig, TeacherSpec
from pogrl.learner.lazy import lazy_exports

if TYPE_CHECKING:
    from pogrl.learner.distill.agent import Distill
    from pogrl.learner.distill.learning import policy_kl

__all__ = ["Distill", "DistillConfig", "TeacherSpec", "policy_kl"]

__getattr__ = lazy_exports(__name__, {
    "Distill": "pogrl.learner.distill.agent",
    "policy_kl": "pogrl.learner.distill.learning",
})
