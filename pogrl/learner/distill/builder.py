"""Teacher-student distillation in the algorithm registry."""

from __future__ import annotations

from typing import Any

from pogrl.learner.distill.config import DistillConfig
from pogrl.learner.distill.teacher import resolve_teacher, teacher_policy_spec
from pogrl.learner.registry import AgentContext, AlgorithmBuilder, single_learner
from pogrl.policy.history import HistoryLayout
from pogrl.proto import PolicySpec


def student_policy_spec(config: DistillConfig, layout: HistoryLayout) -> PolicySpec:
    """The student: the teacher's kind of policy, on the same history input, of its own size."""
    teacher = teacher_policy_spec(config, layout)
    return PolicySpec(kind=teacher.kind, input_dim=layout.input_dim, action_dim=layout.action_dim,
                      hidden=list(config.hidden), activation=config.activation)


def _build(config: DistillConfig, context: AgentContext) -> Any:
    from pogrl.learner.distill.agent import Distill  # torch: only the learner builds an agent
    from pogrl.learner.distill.teacher import read_teacher
    from pogrl.policy.teacher import TeacherStudentNet

    expected = teacher_policy_spec(config, context.layout)
    assert config.teacher is not None
    spec, tensors = read_teacher(config.teacher)
    if spec != expected:
        raise ValueError(f"distill.teacher {config.teacher}: its policy is {spec}, the run config says {expected} "
                         "(the teacher changed since the config was resolved)")
    net = TeacherStudentNet(student_policy_spec(config, context.layout), spec)
    net.teacher.load_state_dict(tensors)
    if spec.kind == "squashed_gaussian":  # the student acts inside the same bounds
        net.student.action_scale.copy_(net.teacher.action_scale)
        net.student.action_bias.copy_(net.teacher.action_bias)
    return Distill(net, config)


BUILDER = AlgorithmBuilder(name="distill", section="distill", config=DistillConfig, family="on-policy",
                           policy_spec=student_policy_spec, teacher_spec=teacher_policy_spec, build=_build,
                           resolve=resolve_teacher,
                           constraints=(single_learner("distill", "its batches are not split among ranks yet"),),
                           preload=("pogrl.learner.distill.agent",),
                           summary="teacher-student distillation: a partial-view student fits a full-view teacher "
                                   "(KL, DAgger mixing)")
