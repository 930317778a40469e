"""The teacher of a run config: read once from its run's policy.pt, kept in config.yaml, checked against the task."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from pogrl.learner.distill.builder import student_policy_spec
from pogrl.learner.distill.teacher import teacher_policy_spec
from pogrl.learner.policy_spec import expected_policy_spec
from pogrl.policy.history import HistoryLayout
from pogrl.policy.networks import PolicyNet
from pogrl.policy.recurrent_networks import RecurrentPolicyNet
from pogrl.proto import PolicySpec
from pogrl.services.config.settings import ConfigError, build_config, dump_config, load_config
from tests.learner.distill.teachers import balancing_teacher, cartpole_layout, write_teacher


def _distill(teacher: Path, **more: object) -> dict[str, object]:
    return {"task": "cartpole", "mask": "1,3", "algo": "distill", "distill": {"teacher": str(teacher), **more}}


def test_the_teacher_spec_is_read_once_and_config_yaml_keeps_it(tmp_path: Path) -> None:
    layout = cartpole_layout()
    teacher = balancing_teacher(layout)
    config = build_config(_distill(write_teacher(tmp_path / "teacher", teacher, layout), hidden=[5]))
    assert teacher_policy_spec(config.distill, layout) == teacher.spec
    assert student_policy_spec(config.distill, layout) == PolicySpec(
        kind="categorical", input_dim=layout.input_dim, action_dim=2, hidden=[5], activation="tanh")
    assert expected_policy_spec(config, layout).hidden == [5]
    dump_config(config, tmp_path / "config.yaml")
    (tmp_path / "teacher" / "policy.pt").unlink()  # actors never read the teacher's files: config.yaml suffices
    assert load_config(tmp_path / "config.yaml") == config


def test_a_missing_or_crafted_teacher_is_a_config_error_naming_its_path(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=re.escape(f"distill.teacher {tmp_path / 'none'}: no policy at")):
        build_config(_distill(tmp_path / "none"))
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "policy.pt").write_bytes(b"not a torch file")
    with pytest.raises(ConfigError, match=re.escape(f"distill.teacher {tmp_path / 'junk'}: ") + ".*unreadable"):
        build_config(_distill(tmp_path / "junk"))


def test_a_recurrent_teacher_is_refused(tmp_path: Path) -> None:
    layout = HistoryLayout(obs_dim=4, action_dim=2, discrete=True, length=1)
    spec = PolicySpec(kind="categorical", input_dim=layout.input_dim, action_dim=2, hidden=[4], activation="tanh",
                      lstm_hidden=3)
    path = write_teacher(tmp_path / "lstm", RecurrentPolicyNet(spec), layout)
    with pytest.raises(ConfigError, match=r"recurrent \(ppo-lstm\) policy cannot teach"):
        build_config(_distill(path))


@pytest.mark.parametrize(("layout", "message"), [
    (HistoryLayout(obs_dim=4, action_dim=2, discrete=False), "its policy's actions are continuous, this task's are "
                                                             "discrete"),
    (HistoryLayout(obs_dim=4, action_dim=3, discrete=True), "its policy has 3 actions, this task 2"),
    (HistoryLayout(obs_dim=4, action_dim=2, discrete=True, length=3),
     "its policy reads 21 inputs, this task's history of 4 frames 28"),
])
def test_a_teacher_that_does_not_fit_the_task_is_named(tmp_path: Path, layout: HistoryLayout, message: str) -> None:
    spec = PolicySpec(kind="categorical" if layout.discrete else "gaussian", input_dim=layout.input_dim,
                      action_dim=layout.action_dim, hidden=[4], activation="tanh")
    config = build_config(_distill(write_teacher(tmp_path / "t", PolicyNet(spec), layout)))
    with pytest.raises(ValueError, match=re.escape(f"distill.teacher {tmp_path / 't'}: {message}")):
        expected_policy_spec(config, cartpole_layout())


def test_no_teacher_is_named_where_the_policy_is_derived() -> None:
    config = build_config({"algo": "distill"})  # a config without one still shows and validates
    with pytest.raises(ValueError, match="distill needs a teacher: pogrl train --teacher RUN_DIR"):
        expected_policy_spec(config, cartpole_layout())
