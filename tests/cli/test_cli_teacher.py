"""`pogrl train --teacher`: a teacher that cannot be used ends the command with one line naming its path, exit 2,
before anything starts."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from pogrl.cli.main import app
from pogrl.policy.history import HistoryLayout
from pogrl.policy.networks import PolicyNet
from pogrl.proto import PolicySpec
from tests.learner.distill.teachers import write_teacher


def _train(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, ["train", "--in-process", "--no-api", "--no-progress", "--steps", "64", *args])
    return result.exit_code, result.output


def test_a_missing_teacher_is_one_line_exit_2(tmp_path: Path) -> None:
    code, output = _train("--algo", "distill", "--teacher", str(tmp_path / "nowhere"), "--run-dir", str(tmp_path / "r"))
    assert code == 2
    nowhere = tmp_path / "nowhere"
    assert output.strip().splitlines() == [f"invalid config: distill.teacher {nowhere}: no policy at {nowhere} (a run "
                                           "writes policy.pt when it finishes)"]
    assert not (tmp_path / "r").exists()


def test_a_teacher_of_another_task_is_one_line_exit_2(tmp_path: Path) -> None:
    layout = HistoryLayout(obs_dim=6, action_dim=3, discrete=True)  # Acrobot's
    spec = PolicySpec(kind="categorical", input_dim=layout.input_dim, action_dim=3, hidden=[4], activation="tanh")
    teacher = write_teacher(tmp_path / "acrobot", PolicyNet(spec), layout)
    code, output = _train("--task", "cartpole", "--algo", "distill", "--teacher", str(teacher),
                          "--run-dir", str(tmp_path / "r"))
    assert code == 2
    assert output.strip().splitlines() == [f"invalid config: distill.teacher {teacher}: its policy has 3 actions, "
                                           "this task 2"]
    assert not (tmp_path / "r").exists()


def test_a_teacher_for_an_algorithm_without_one_is_refused(tmp_path: Path) -> None:
    code, output = _train("--algo", "ppo", "--teacher", str(tmp_path), "--run-dir", str(tmp_path / "r"))
    assert code == 2
    assert "--teacher goes with an algorithm that takes a teacher (--algo distill); algo is ppo" in output
