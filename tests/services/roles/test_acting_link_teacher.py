"""A distillation run's actors take the student and its teacher from one weights message, checked against the run
config's specs (the teacher's from config.yaml, never from its files or the peer)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pogrl.policy.teacher import TeacherActingPolicy
from pogrl.proto import NDArray
from pogrl.services.config.settings import RunConfig, build_config
from tests.learner.distill.teachers import balancing_teacher, cartpole_layout, write_teacher
from tests.services.roles.test_acting_link_weights import Linked, real_weights, with_tensors


@pytest.fixture
def config(tmp_path: Path) -> RunConfig:
    layout = cartpole_layout()
    teacher = write_teacher(tmp_path / "teacher", balancing_teacher(layout), layout)
    return build_config({"task": "cartpole", "mask": "1,3", "algo": "distill",
                         "distill": {"teacher": str(teacher), "hidden": [8]}})


def test_the_student_and_its_teacher_are_taken_from_one_message(config: RunConfig) -> None:
    weights = real_weights(config, version=2)
    linked = Linked(config)
    linked.send(weights)
    assert linked.held() == (0, 2)
    assert linked.link.rejections.counts == {}
    policy = linked.link.policy
    assert isinstance(policy, TeacherActingPolicy)
    teacher_head = weights.tensors["teacher.body.2.weight"].to_numpy()
    np.testing.assert_array_equal(policy.teacher.net.body[2].weight.detach().numpy(), teacher_head)


@pytest.mark.parametrize("change", ["no teacher", "another teacher shape", "student tensors unprefixed"])
def test_weights_without_the_runs_teacher_are_rejected_and_counted(config: RunConfig, change: str) -> None:
    weights = real_weights(config, version=2)
    if change == "no teacher":
        forged = with_tensors(weights, **{name: None for name in weights.tensors if name.startswith("teacher.")})
    elif change == "another teacher shape":
        forged = with_tensors(weights, **{"teacher.body.0.weight": NDArray.from_numpy(np.zeros((3, 28), np.float32))})
    else:
        forged = with_tensors(weights, **{name: None for name in weights.tensors if name.startswith("student.")},
                              **{name[len("student."):]: t for name, t in weights.tensors.items()
                                 if name.startswith("student.")})
    linked = Linked(config)
    linked.send(forged)
    assert linked.link.policy is None
    assert linked.link.rejections.counts == {"spec": 1}
