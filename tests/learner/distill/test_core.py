"""A distillation run's learner core: it publishes the student with its teacher, trains the student only, and its
checkpoint (plain tensors) resumes it."""

from __future__ import annotations

from pathlib import Path

import torch

from pogrl.actor.core import task_layout
from pogrl.learner.checkpoint import load_checkpoint, save_checkpoint
from pogrl.learner.on_policy import OnPolicyLearner
from pogrl.services.config.settings import RunConfig, build_config
from pogrl.services.roles.learner_service import build_core
from tests.learner.distill.teachers import balancing_teacher, cartpole_layout, write_teacher


def _config(tmp_path: Path) -> RunConfig:
    layout = cartpole_layout()
    teacher = write_teacher(tmp_path / "teacher", balancing_teacher(layout), layout)
    return build_config({"task": "cartpole", "mask": "1,3", "algo": "distill", "seed": 3,
                         "distill": {"teacher": str(teacher), "hidden": [8]}})


def _core(config: RunConfig) -> OnPolicyLearner:
    task = config.make_task()
    core = build_core(config, "learner", task_layout(task, config.policy_history_length), task)
    assert isinstance(core, OnPolicyLearner)
    return core


def test_the_weights_carry_the_teacher_as_its_run_left_it(tmp_path: Path) -> None:
    config = _config(tmp_path)
    weights = _core(config).weights()
    teacher = balancing_teacher(cartpole_layout()).state_dict()
    assert weights.spec.hidden == [8]
    for name, tensor in teacher.items():
        torch.testing.assert_close(torch.from_numpy(weights.tensors[f"teacher.{name}"].to_numpy().copy()), tensor)
    assert {n for n in weights.tensors if not n.startswith("teacher.")} == {
        "student.body.0.weight", "student.body.0.bias", "student.body.2.weight", "student.body.2.bias"}


def test_the_checkpoint_round_trips_the_student_and_its_teacher(tmp_path: Path) -> None:
    config = _config(tmp_path)
    core = _core(config)
    with torch.no_grad():
        for parameter in core.algorithm.policy.parameters():
            parameter.add_(0.25)
    save_checkpoint(tmp_path / "checkpoint.pt", core.state_dict())
    resumed = _core(config)
    resumed.load_state_dict(load_checkpoint(tmp_path / "checkpoint.pt"))
    for name, array in core.weights().tensors.items():
        assert (resumed.weights().tensors[name].to_numpy() == array.to_numpy()).all(), name
