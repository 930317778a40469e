"""`pogrl learner --resume-if-present`: a container restarted in place resumes when it has a checkpoint."""

from __future__ import annotations

from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from pogrl.cli.main import app, checkpoint_present
from pogrl.learner.checkpoint import CHECKPOINT_FILE


def test_a_checkpoint_in_the_run_dir_means_resume(tmp_path: Path) -> None:
    assert not checkpoint_present(tmp_path)
    (tmp_path / CHECKPOINT_FILE).write_bytes(b"")
    assert checkpoint_present(tmp_path)


def test_resume_if_present_needs_a_run_dir() -> None:
    with pytest.raises(typer.BadParameter, match="--run-dir"):
        checkpoint_present(None)
    result = CliRunner().invoke(app, ["learner", "--resume-if-present"])
    assert result.exit_code != 0
    assert "--run-dir" in result.output
