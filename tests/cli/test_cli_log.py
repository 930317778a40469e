"""`pogrl train --log`: the loggers a run writes, and a clear refusal of one that does not exist."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from pogrl.cli.main import app


def test_log_picks_the_files_a_run_writes(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, [
        "train", "--in-process", "--task", "cartpole", "--steps", "256", "--actors", "1", "--set",
        "ppo.batch_steps=128", "--set", "envs_per_actor=2", "--log", "csv", "--no-api", "--no-progress",
        "--run-dir", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "metrics.csv").read_text().count("\n") >= 3  # the header and one row per iteration
    assert not (tmp_path / "metrics.jsonl").exists()


def test_an_unknown_logger_is_one_line_naming_the_field(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["train", "--task", "cartpole", "--log", "jsonl,parquet", "--no-api",
                                      "--run-dir", str(tmp_path)])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == ["invalid config: log.1: Input should be 'jsonl', 'csv', "
                                                   "'tensorboard' or 'wandb'"]
