"""The distillation loss: KL(teacher || student) on the states the batch visited, in closed form."""

from __future__ import annotations

import torch
from torch.nn.functional import log_softmax

from pogrl.policy.networks import PolicyNet


def categorical_kl(teacher_logits: torch.Tensor, student_logits: torch.Tensor) -> torch.Tensor:
    """[n] KL(softmax(teacher) || softmax(student)) = sum_a p_t(a) (log p_t(a) - log p_s(a))."""
    teacher_log_p = log_softmax(teacher_logits, dim=-1)
    return (teacher_log_p.exp() * (teacher_log_p - log_softmax(student_logits, dim=-1))).sum(-1)


def gaussian_kl(teacher_mean: torch.Tensor, teacher_log_std: torch.Tensor, student_mean: torch.Tensor,
                student_log_std: torch.Tensor) -> torch.Tensor:
    """[n] KL of two diagonal Gaussians, summed over the action dimensions:
    log(s_s / s_t) + (s_t^2 + (m_t - m_s)^2) / (2 s_s^2) - 1/2 per dimension."""
    variance_ratio = (2.0 * (teacher_log_std - student_log_std)).exp()
    mean_term = (teacher_mean - student_mean).square() * (-2.0 * student_log_std).exp()
    return (student_log_std - teacher_log_std + 0.5 * (variance_ratio + mean_term) - 0.5).sum(-1)


def _gaussian_parameters(net: PolicyNet, inputs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The (pre-tanh, for a squashed Gaussian) mean and log std, each [n, action_dim]."""
    if net.spec.kind == "squashed_gaussian":
        return net.mean_log_std(inputs)
    mean = net.body(net.normalize(inputs))
    return mean, net.log_std.expand_as(mean)


def policy_kl(teacher: PolicyNet, teacher_inputs: torch.Tensor, student: PolicyNet,
              student_inputs: torch.Tensor) -> torch.Tensor:
    """[n] KL(teacher(teacher_inputs) || student(student_inputs)) of two policies of one kind.

    Squashed Gaussians with the same action bounds: the tanh and the affine map are one bijection for both, and KL
    is unchanged by a bijection applied to both sides, so it is the KL of the Gaussians before the squash.
    """
    if teacher.spec.kind != student.spec.kind:
        raise ValueError(f"a {teacher.spec.kind} teacher and a {student.spec.kind} student")
    if teacher.spec.kind == "categorical":
        teacher_logits = teacher.body(teacher.normalize(teacher_inputs))
        return categorical_kl(teacher_logits, student.body(student.normalize(student_inputs)))
    return gaussian_kl(*_gaussian_parameters(teacher, teacher_inputs), *_gaussian_parameters(student, student_inputs))
