"""`pogrl train --algo distill --teacher RUN` as real processes over Zenoh on loopback: the actors take the
student's and the teacher's weights from the bus, the mixing follows the broadcast schedule, and the run leaves a
student that `pogrl eval` plays on the partial view."""

from __future__ import annotations

import json
import signal
import subprocess
from pathlib import Path

import pytest

from pogrl.policy.saved import load_policy
from tests.integration.processes import pogrl_command, processes_mentioning, train_command
from tests.learner.distill.teachers import balancing_teacher, cartpole_layout, write_teacher

MASKED_CARTPOLE = ("--task", "cartpole", "--mask", "1,3")  # CartPole without its velocities


def _run(args: list[str], timeout: float) -> subprocess.CompletedProcess[bytes]:
    """Run a pogrl command to its end; past `timeout` it is stopped as Ctrl-C stops it (every process it started)."""
    process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        stdout, stderr = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.send_signal(signal.SIGINT)
        process.communicate(timeout=60)
        pytest.fail(f"{' '.join(args[:6])} ... ran past {timeout} s")
    assert process.returncode == 0, stderr.decode()[-3000:]
    return subprocess.CompletedProcess(args, process.returncode, stdout, stderr)


def _metrics(run_dir: Path) -> list[dict[str, float]]:
    return [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]


def _evaluate(run_dir: Path, obs: str, episodes: int) -> dict[str, float]:
    result = _run(pogrl_command("eval", "--run-dir", str(run_dir), "--obs", obs, "--episodes", str(episodes)), 300)
    return json.loads(result.stdout)


def test_a_student_distils_from_a_teacher_with_exact_counts_and_evaluates(tmp_path: Path) -> None:
    layout = cartpole_layout()
    teacher = write_teacher(tmp_path / "teacher", balancing_teacher(layout), layout)
    run_dir = tmp_path / "student"
    _run(train_command(*MASKED_CARTPOLE, "--algo", "distill", "--teacher", str(teacher), "--obs", "guided",
                       "--steps", "1024", "--actors", "2", "--run-dir", str(run_dir),
                       "--set", "envs_per_actor=2", "--set", "distill.batch_steps=256",
                       "--set", "distill.minibatches=4", "--set", "distill.epochs=2", "--set", "distill.hidden=[16]"),
         timeout=240)
    summary = json.loads((run_dir / "summary.json").read_text())
    assert (summary["global_samples"], summary["iterations"], summary["policy_version"]) == (1024, 4, 4)
    assert summary["dropped"] == {}
    assert summary["duplicates"] == 0
    metrics = _metrics(run_dir)
    assert [m["batch_samples"] for m in metrics] == [256] * 4
    for record in metrics:
        assert record["distill/teacher_share"] + record["mix/partial_fraction"] == pytest.approx(1.0)
    assert metrics[0]["distill/teacher_share"] > 0.5  # the schedule starts on the full view: the teacher acts
    # from n_mix (512) on, p_partial is 1: only the student acts, but for the views of each environment's first step
    # of batch 3, drawn as that observation arrived (under batch 2's p_partial): at most 4 of its rows
    assert metrics[2]["distill/teacher_share"] * 256 <= 4
    assert metrics[3]["distill/teacher_share"] == 0.0
    saved = load_policy(run_dir)
    assert saved.spec.hidden == [16]  # the student alone, without its teacher
    assert not any(name.startswith("teacher") for name in saved.state_dict)
    result = _evaluate(run_dir, "partial", 3)
    assert (result["episodes"], result["view"]) == (3, "partial")
    assert processes_mentioning(str(run_dir)) == []


@pytest.mark.slow  # two learning runs and evaluations (5-20 minutes on 2 shared cores)
@pytest.mark.timeout(2700)
def test_a_partial_view_student_gets_within_10_percent_of_its_full_view_ppo_teacher(tmp_path: Path) -> None:
    teacher, student = tmp_path / "teacher", tmp_path / "student"
    _run(train_command(*MASKED_CARTPOLE, "--algo", "ppo", "--obs", "full", "--steps", "100000", "--actors", "2",
                       "--run-dir", str(teacher)), timeout=1500)
    _run(train_command(*MASKED_CARTPOLE, "--algo", "distill", "--teacher", str(teacher), "--obs", "guided",
                       "--steps", "50000", "--actors", "2", "--run-dir", str(student)), timeout=900)
    teacher_return = _evaluate(teacher, "full", 20)["mean"]
    student_return = _evaluate(student, "partial", 20)["mean"]
    print(f"teacher (full view) {teacher_return:.1f}, student (partial view) {student_return:.1f}")
    assert teacher_return >= 150  # the teacher learned the task
    assert student_return >= 0.9 * teacher_return
