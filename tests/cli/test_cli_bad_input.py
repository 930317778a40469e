"""Bad CLI and state input ends in one line on stderr naming the file or field, exit code 2, no traceback,
and nothing started; crafted pickles are refused before their code runs."""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from typer.testing import CliRunner

from pogrl.cli.main import _check_run, app
from pogrl.learner.checkpoint import CHECKPOINT_FILE, load_checkpoint
from pogrl.policy.files import ArtifactError
from pogrl.scheduler.persistence import SCHEDULER_STATE_FILE
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import build_config, dump_config, load_config
from pogrl.services.roles.learner_service import LearnerService
from pogrl.services.runtime.launcher import CONFIG_FILE, train_in_process
from tests.learner.crafted import write_crafted

TINY = {"task": "cartpole", "mask": "1,3", "obs": "guided", "n_mix": 512, "actors": 1, "envs_per_actor": 2,
        "chunk_rows": 16, "ppo": {"batch_steps": 64, "minibatches": 2, "epochs": 1}, "mixing_interval_s": 0.05,
        "steps": 256}


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    run_dir = tmp_path_factory.mktemp("finished")
    train_in_process(build_config(TINY), run_dir)
    return run_dir


@pytest.fixture
def run_copy(finished_run: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(finished_run, tmp_path / "run"))


def one_line_error(*args: str) -> str:
    """Run the CLI in this process (nothing is started on these paths); its one stderr line."""
    result = CliRunner().invoke(app, list(args))
    assert result.exit_code == 2, (result.output, result.exception)
    assert isinstance(result.exception, SystemExit)  # an uncaught exception would be kept here instead
    stderr = result.stderr.strip()
    assert "Traceback" not in stderr
    assert len(stderr.splitlines()) == 1, stderr
    return stderr


def train(*args: str) -> str:
    return one_line_error("train", "--no-api", "--no-progress", *args)


def test_a_missing_config_file_is_named(tmp_path: Path) -> None:
    path = tmp_path / "missing.yaml"
    assert f"cannot read {path}" in train("--config", str(path))


def test_malformed_yaml_is_named_with_its_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("task: cartpole\nsteps: [1, 2\n")
    error = train("--config", str(path))
    assert f"{path} is not valid YAML" in error
    assert "line 3" in error


def test_a_malformed_config_in_a_resumed_run_dir_is_named(run_copy: Path) -> None:
    (run_copy / CONFIG_FILE).write_text("task: cartpole\n  steps: : 3\n")
    assert f"{run_copy / CONFIG_FILE} is not valid YAML" in train("--resume", str(run_copy))


def test_an_unknown_gym_id_is_named(tmp_path: Path) -> None:
    error = train("--task", "gym:NoSuchEnv-v0", "--run-dir", str(tmp_path / "run"))
    assert "task 'gym:NoSuchEnv-v0'" in error
    assert "NoSuchEnv" in error.split(":", 2)[-1]
    assert not (tmp_path / "run").exists()  # nothing was started, not even the run directory


def test_no_actor_in_one_process_is_refused(tmp_path: Path) -> None:
    error = train("--in-process", "--actors", "0", "--steps", "64", "--run-dir", str(tmp_path / "run"))
    assert error.startswith("--actors 0")
    assert "use --actors >= 1" in error


def test_no_local_actor_is_the_robot_workflow_and_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _check_run(build_config({**TINY, "actors": 0}), in_process=False, run_dir=tmp_path)
    assert "the run waits for external actors (e.g. pogrl robot --run-dir" in capsys.readouterr().err


def test_a_corrupt_scheduler_state_is_named_with_the_way_out(run_copy: Path) -> None:
    path = run_copy / SCHEDULER_STATE_FILE
    path.write_text('{"format": 1, "run_id": "run", "global_')
    error = train("--resume", str(run_copy), "--steps", "512")
    assert error.startswith(f"{path} is not a scheduler state file")
    assert "delete it to take the counter from the learner's checkpoint" in error


def test_the_scheduler_process_refuses_a_corrupt_state_in_one_line(run_copy: Path) -> None:
    path = run_copy / SCHEDULER_STATE_FILE
    state = json.loads(path.read_text())
    del state["seq"]
    path.write_text(json.dumps(state))
    error = one_line_error("scheduler", "--config", str(run_copy / CONFIG_FILE), "--run-dir", str(run_copy),
                           "--resume")
    assert error.startswith(f"{path} is not a scheduler state file")
    assert "no 'seq'" in error


def test_a_corrupt_checkpoint_is_named_with_its_cause(run_copy: Path) -> None:
    path = run_copy / CHECKPOINT_FILE
    path.write_bytes(path.read_bytes()[:100])
    error = train("--resume", str(run_copy), "--steps", "512")
    assert error.startswith(f"{path}: unreadable")
    assert "zip archive" in error


def test_a_checkpoint_that_does_not_fit_the_config_is_named(run_copy: Path) -> None:
    config = load_config(run_copy / CONFIG_FILE)
    dump_config(config.model_copy(update={"ppo": dataclasses.replace(config.ppo, hidden=(7,))}),
                run_copy / CONFIG_FILE)
    error = train("--resume", str(run_copy), "--steps", "512")
    assert error.startswith(f"{run_copy / CHECKPOINT_FILE} does not fit the run's config.yaml")


@pytest.mark.parametrize("steps", ["64", "256"])
def test_a_budget_the_run_already_has_is_refused(finished_run: Path, steps: str) -> None:
    samples = load_checkpoint(finished_run / CHECKPOINT_FILE)["counters"]["accepted_samples"]
    error = train("--resume", str(finished_run), "--steps", steps)
    assert error.startswith(f"--steps {steps}: the run in {finished_run} already has {samples} samples")


def test_a_crafted_checkpoint_never_runs_on_resume(run_copy: Path) -> None:
    marker = run_copy / "marker"
    path = write_crafted(run_copy / CHECKPOINT_FILE, marker)
    error = train("--resume", str(run_copy), "--steps", "512")
    assert not marker.exists()
    assert error.startswith(f"{path}: refused")
    assert "written by an older pogrl or not a pogrl file" in error


def test_the_learner_resume_path_never_runs_a_crafted_checkpoint(run_copy: Path) -> None:
    marker = run_copy / "marker"
    write_crafted(run_copy / CHECKPOINT_FILE, marker, raw=True)
    config = load_config(run_copy / CONFIG_FILE)
    with pytest.raises(ArtifactError, match="written by an older pogrl or not a pogrl file"):
        LearnerService(MemoryBus(MemoryHub()), config, run_copy, resume=True)
    assert not marker.exists()


@pytest.mark.parametrize("command", ["eval", "export"])
def test_a_crafted_policy_never_runs_in_eval_or_export(run_copy: Path, command: str) -> None:
    marker = run_copy / "marker"
    path = write_crafted(run_copy / "policy.pt", marker)
    done = subprocess.run([sys.executable, "-m", "pogrl.cli.main", command, "--run-dir", str(run_copy)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert done.stderr.strip().splitlines() == [done.stderr.strip()]
    assert done.stderr.startswith(f"{path}: refused")
    assert not marker.exists()


def test_the_saved_files_of_a_real_run_load_with_weights_only(finished_run: Path) -> None:
    for name in (CHECKPOINT_FILE, "policy.pt"):
        torch.load(finished_run / name, weights_only=True)
