"""Without a progress bar, one line per learner iteration on stdout (what `docker logs` shows)."""

from __future__ import annotations

import pytest

from pogrl.services.runtime.progress import Progress
from tests.scheduler.test_core import report


def test_a_line_per_new_iteration_without_a_bar(capsys: pytest.CaptureFixture[str]) -> None:
    progress = Progress(1000, enabled=False)
    for accepted, iteration in [(0, 0), (100, 1), (150, 1), (300, 2)]:
        progress.update(None, report(accepted, iteration=iteration, return_last40=12.5))
    progress.close()
    assert capsys.readouterr().out.splitlines() == [
        "iteration 1: 100/1000 samples, return_last40 12.5, p_partial -",
        "iteration 2: 300/1000 samples, return_last40 12.5, p_partial -",
    ]


def test_no_lines_beside_a_bar(capsys: pytest.CaptureFixture[str]) -> None:
    progress = Progress(1000, enabled=True)
    progress.update(None, report(100, iteration=1))
    progress.close()
    assert capsys.readouterr().out == ""


def test_start_up_says_what_it_waits_for_once(capsys: pytest.CaptureFixture[str]) -> None:
    progress = Progress(1000, enabled=False)
    for _ in range(3):
        progress.update(None, None)
    progress.update(None, report(0))
    progress.update(None, report(0))
    progress.close()
    assert capsys.readouterr().err.splitlines() == ["waiting for the learner", "waiting for the actors' first samples"]
