"""A student acting with its teacher: one module for the learner, one acting policy for the actors.

The learner's module holds the student (`student.*` tensors) and the frozen teacher (`teacher.*`); one weights
message carries both, its spec is the student's, and actors know the teacher's spec from the run config
(`signature_with_teacher` names what they check). On each row, whose view the actor drew, the student acts on
the partial-view history and the teacher on the full-view history; a run saves and exports the student alone
(`deployed_module`).
"""

from __future__ import annotations

import msgspec
import numpy as np
from torch import nn

from pogrl.policy.acting import ActingPolicy, TensorSignature, tensor_signature
from pogrl.policy.networks import PolicyNet
from pogrl.proto import PolicySpec, PolicyWeights

STUDENT, TEACHER = "student.", "teacher."
TEACHER_SEED_OFFSET = 1 << 31  # the teacher's noise stream, apart from every version's student stream


class TeacherStudentNet(nn.Module):
    """The student being trained and its teacher, frozen; `spec` is the student's."""

    def __init__(self, spec: PolicySpec, teacher_spec: PolicySpec) -> None:
        super().__init__()
        self.spec = spec
        self.student = PolicyNet(spec)
        self.teacher = PolicyNet(teacher_spec)
        self.teacher.requires_grad_(False)

    def deployed(self) -> PolicyNet:
        """The student alone: what the run saves, evaluates and exports."""
        return self.student


def deployed_module(module: nn.Module) -> nn.Module:
    """The part of an acting module a run saves as its policy: a student without its teacher, else the module."""
    return module.deployed() if isinstance(module, TeacherStudentNet) else module


def signature_with_teacher(spec: PolicySpec, teacher: PolicySpec | None) -> TensorSignature:
    """The tensors of a weights message: the policy's own, or with a teacher the student's and the teacher's."""
    if teacher is None:
        return tensor_signature(spec)
    return {**{STUDENT + name: t for name, t in tensor_signature(spec).items()},
            **{TEACHER + name: t for name, t in tensor_signature(teacher).items()}}


def _part(weights: PolicyWeights, prefix: str, spec: PolicySpec) -> PolicyWeights:
    tensors = {name[len(prefix):]: array for name, array in weights.tensors.items() if name.startswith(prefix)}
    return msgspec.structs.replace(weights, spec=spec, tensors=tensors)


class TeacherActingPolicy(ActingPolicy):
    """The student's acting policy with its teacher: `act_views` acts each row with the student on its partial-view
    history where the row's view was drawn partial, with the teacher on its full-view history where it was drawn
    full (DAgger's mixing, at the broadcast p_partial); `act` is the student's alone."""

    needs_view_histories = True  # the actor keeps a full-view and a partial-view history window beside its own

    def __init__(self, weights: PolicyWeights, teacher_spec: PolicySpec, seed: int) -> None:
        super().__init__(_part(weights, STUDENT, weights.spec), seed)
        self.teacher = ActingPolicy(_part(weights, TEACHER, teacher_spec), seed + TEACHER_SEED_OFFSET)

    def act_views(self, partial_rows: np.ndarray, partial_inputs: np.ndarray,
                  full_inputs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Actions and log-probabilities (under whichever acted) of every row: the student's where
        `partial_rows`, the teacher's elsewhere."""
        rows = np.asarray(partial_rows, dtype=bool)
        n, action_dim = len(rows), self.net.spec.action_dim
        actions = np.zeros(n, np.int64) if self.discrete else np.zeros((n, action_dim), np.float32)
        log_probs = np.zeros(n, np.float32)
        for chosen, act, inputs in ((rows, super().act, partial_inputs), (~rows, self.teacher.act, full_inputs)):
            index = np.flatnonzero(chosen)
            if len(index):
                actions[index], log_probs[index] = act(inputs[index])
        return actions, log_probs

