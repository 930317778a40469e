"""`pogrl config show|schema|docs`, `pogrl train --set` and the CLI's listed choices: a bad value is one line
naming the field (or the choices), exit code 2, no traceback, nothing started."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from pogrl.cli.config import reference
from pogrl.cli.main import app
from pogrl.services.config.settings import build_config, run_config_schema


def invoke(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(app, list(args), env={"COLUMNS": "240", "TERMINAL_WIDTH": "240"})
    if result.exit_code not in (0, 2):
        raise AssertionError((result.output, result.exception))
    return result.exit_code, result.stdout, result.stderr


def one_line_error(*args: str) -> str:
    code, _, stderr = invoke(*args)
    assert code == 2
    assert "Traceback" not in stderr
    assert len(stderr.strip().splitlines()) == 1, stderr
    return stderr.strip()


def test_show_prints_the_resolved_config_with_the_flags_and_sets_applied() -> None:
    code, stdout, _ = invoke("config", "show", "--task", "hopper", "--algo", "copos", "--steps", "5000",
                             "--set", "copos.hidden=[64,64]", "--set", "steps=99")
    assert code == 0
    shown = yaml.safe_load(stdout)
    assert shown == build_config({"task": "hopper", "algo": "copos", "steps": 5000,
                                  "copos": {"hidden": [64, 64]}}).model_dump(mode="json")
    assert shown["copos"]["batch_steps"] == 2000  # the task preset
    assert "# Sample budget of the run. [default: 100000]" in stdout


def test_show_reads_a_config_file_under_the_sets(tmp_path: Path) -> None:
    path = tmp_path / "run.yaml"
    path.write_text("algo: sac\nsac: {lr: 0.001, batch_size: 64}\n")
    _, stdout, _ = invoke("config", "show", "--config", str(path), "--set", "sac.lr=5e-4")
    sac = yaml.safe_load(stdout)["sac"]
    assert (sac["lr"], sac["batch_size"]) == (0.0005, 64)


def test_schema_is_the_run_configs_json_schema() -> None:
    code, stdout, _ = invoke("config", "schema")
    assert code == 0
    assert json.loads(stdout) == run_config_schema()


def test_docs_prints_the_reference() -> None:
    assert invoke("config", "docs")[1] == reference()


@pytest.mark.parametrize("command", [["train", "--no-api", "--no-progress"], ["config", "show"]])
@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--set", "ppo.lrr=1"], "unknown field ppo.lrr (did you mean ppo.lr?)"),
        (["--set", "nosection.x=1"], "unknown field nosection"),
        (["--set", "ppo.lr"], "expected FIELD=VALUE"),
        (["--set", "ppo.lr=fast"], "ppo.lr: Input should be a valid number"),
        (["--set", "copos.hidden=[64,"], "is not a YAML value"),
    ],
)
def test_a_bad_set_is_one_line_naming_the_field(command: list[str], args: list[str], expected: str) -> None:
    assert expected in one_line_error(*command, *args)


def test_a_flag_wins_over_its_set() -> None:
    code, stdout, _ = invoke("config", "show", "--set", "seed=3", "--seed", "4")
    assert code == 0
    assert yaml.safe_load(stdout)["seed"] == 4


def test_set_is_refused_with_resume(tmp_path: Path) -> None:
    error = one_line_error("train", "--resume", str(tmp_path), "--set", "ppo.lr=1e-3")
    assert error.startswith("--set does not go with --resume")
    assert str(tmp_path / "config.yaml") in error


@pytest.mark.parametrize(
    ("args", "choices"),
    [
        (["train", "--algo", "dqn"], "known: ppo, ppo-lstm, copos, trpo, sac"),  # and any a plugin registers
        (["train", "--obs", "sometimes"], "'full', 'partial', 'guided'"),
        (["train", "--guided-mode", "both"], "'act', 'relabel'"),
        (["config", "show", "--algo", "dqn"], "known: ppo, ppo-lstm, copos, trpo, sac"),
        (["export", "--run-dir", ".", "--format", "tflite"], "'onnx', 'torchscript'"),
        (["eval", "--run-dir", ".", "--obs", "guided"], "'partial', 'full'"),
    ],
)
def test_a_value_outside_the_choices_is_refused_with_the_choices(args: list[str], choices: str) -> None:
    code, _, stderr = invoke(*args)
    assert code == 2
    assert choices in stderr


@pytest.mark.parametrize(
    ("args", "shown"),
    [
        (["train", "--help"], ["ppo, ppo-lstm, copos", "full|partial|guided", "act|relabel", "--set"]),
        (["export", "--help"], ["onnx|torchscript"]),
        (["config", "show", "--help"], ["ppo, ppo-lstm, copos", "--set"]),
    ],
)
def test_help_lists_the_choices(args: list[str], shown: list[str]) -> None:
    code, stdout, _ = invoke(*args)
    assert code == 0
    for text in shown:
        assert text in stdout
