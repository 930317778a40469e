"""Distillation as an on-policy algorithm: batches of the states the mixed policy visited, the student fit to the
teacher on each of them, whoever acted."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
import torch

from pogrl.learner.distill.config import DistillConfig
from pogrl.learner.distill.learning import policy_kl
from pogrl.learner.minibatches import minibatch_epochs
from pogrl.learner.rollout import segment_inputs
from pogrl.learner.views import View
from pogrl.policy.history import HistoryLayout
from pogrl.policy.teacher import TeacherStudentNet
from pogrl.proto import TrajectoryChunk


class DistillBatch(NamedTuple):
    student_inputs: torch.Tensor  # [n, input_dim] partial-view histories
    teacher_inputs: torch.Tensor  # [n, input_dim] full-view histories of the same steps
    partial: torch.Tensor  # [n] bool: the student acted the step (its view was drawn partial), else the teacher

    @property
    def size(self) -> int:
        return len(self.partial)


def distill_batch(chunks: Sequence[TrajectoryChunk], layout: HistoryLayout) -> DistillBatch:
    """Both views' histories of every new row, and who acted it."""
    student = [segment_inputs(chunk, layout, "partial")[0][: chunk.n_new] for chunk in chunks]
    teacher = [segment_inputs(chunk, layout, "full")[0][: chunk.n_new] for chunk in chunks]
    acted = [chunk.acted_partial.to_numpy()[chunk.n_context : chunk.n_rows] for chunk in chunks]
    return DistillBatch(torch.from_numpy(np.concatenate(student)), torch.from_numpy(np.concatenate(teacher)),
                        torch.from_numpy(np.concatenate(acted).astype(bool)))


class Distill:
    """The student minimises the mean KL(teacher || student) over the batch with Adam, in epochs of minibatches.

    It builds its own batches (the shared loop's `make_batch` path): the student always reads the partial view and
    the teacher the full view, whatever view the run acts on; the run's views only decide who acts.
    """

    gamma = 1.0  # no returns: the loss needs no advantages
    gae_lambda = 1.0

    def __init__(self, policy: TeacherStudentNet, config: DistillConfig) -> None:
        self.config = config
        self.policy = policy
        self.batch_steps = config.batch_steps
        self.optimizer = torch.optim.Adam(policy.student.parameters(), lr=config.lr, eps=1e-5)

    def make_batch(self, chunks: Sequence[TrajectoryChunk], layout: HistoryLayout, view: View,
                   flags: Sequence[np.ndarray] | None = None) -> DistillBatch:
        return distill_batch(chunks, layout)

    def update(self, batch: DistillBatch, generator: torch.Generator) -> dict[str, float]:
        student, teacher = self.policy.student, self.policy.teacher

        def loss(idx: torch.Tensor) -> tuple[torch.Tensor, dict[str, float]]:
            kl = policy_kl(teacher, batch.teacher_inputs[idx], student, batch.student_inputs[idx]).mean()
            return kl, {"loss/kl": float(kl.detach())}

        with torch.no_grad():
            before = float(policy_kl(teacher, batch.teacher_inputs, student, batch.student_inputs).mean())
        info = minibatch_epochs(batch.size, self.config.minibatches, self.config.epochs, generator, loss, student,
                                self.optimizer, self.config.max_grad_norm)
        return {**info, "distill/kl_before": before,
                "distill/teacher_share": 1.0 - float(batch.partial.float().mean())}

    def state_dict(self) -> dict[str, Any]:
        return {"model": self.policy.state_dict(), "optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.policy.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])
