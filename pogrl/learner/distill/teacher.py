"""The teacher: a trained feed-forward policy of a pogrl run, read without unpickling code."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from pogrl.learner.distill.config import DistillConfig, TeacherSpec
from pogrl.policy.history import HistoryLayout
from pogrl.proto import PolicySpec

NO_TEACHER = "distill needs a teacher: pogrl train --teacher RUN_DIR (or distill.teacher: RUN_DIR in the config)"


def read_teacher(path: str) -> tuple[PolicySpec, dict[str, object]]:
    """The spec and tensors of the policy a run directory (or its policy.pt) holds; ValueError naming the path."""
    from pogrl.policy.saved import load_policy  # torch: only where a teacher is read

    try:
        saved = load_policy(Path(path).expanduser())
    except ValueError as error:
        raise ValueError(f"distill.teacher {path}: {error}") from None
    if saved.recurrent:
        raise ValueError(f"distill.teacher {path}: a recurrent (ppo-lstm) policy cannot teach; use a feed-forward "
                         "one (ppo, trpo, copos, sac)")
    return saved.spec, dict(saved.state_dict)


def teacher_spec_of(spec: PolicySpec) -> TeacherSpec:
    return TeacherSpec(kind=spec.kind, input_dim=spec.input_dim, action_dim=spec.action_dim,
                       hidden=tuple(spec.hidden), activation=spec.activation, obs_norm=spec.obs_norm)


def resolve_teacher(config: DistillConfig, steps: int) -> DistillConfig:
    """The section with the teacher's spec read from its files (once: config.yaml then holds it)."""
    if config.teacher is None or config.teacher_spec is not None:
        return config
    spec, _ = read_teacher(config.teacher)
    return dataclasses.replace(config, teacher_spec=teacher_spec_of(spec))


def teacher_policy_spec(config: DistillConfig, layout: HistoryLayout) -> PolicySpec:
    """The teacher's spec, checked against the task's layout; ValueError naming the teacher's path."""
    teacher = config.teacher_spec
    if config.teacher is None or teacher is None:
        raise ValueError(NO_TEACHER)
    where = f"distill.teacher {config.teacher}"
    if (teacher.kind == "categorical") != layout.discrete:
        kinds = {True: "discrete", False: "continuous"}
        raise ValueError(f"{where}: its policy's actions are {kinds[teacher.kind == 'categorical']}, this task's are "
                         f"{kinds[layout.discrete]}")
    if teacher.action_dim != layout.action_dim:
        raise ValueError(f"{where}: its policy has {teacher.action_dim} actions, this task {layout.action_dim}")
    if teacher.input_dim != layout.input_dim:
        raise ValueError(f"{where}: its policy reads {teacher.input_dim} inputs, this task's history of {layout.length}"
                         f" frames {layout.input_dim} (the same task, view size and history_length?)")
    return PolicySpec(kind=teacher.kind, input_dim=teacher.input_dim, action_dim=teacher.action_dim,
                      hidden=list(teacher.hidden), activation=teacher.activation, obs_norm=teacher.obs_norm)
