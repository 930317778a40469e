"""The launcher's stop path: a stopped summary counts only when this launch's learner wrote it, it is finished
like any other, and a fresh run never resumes from a checkpoint an earlier run left behind."""

from __future__ import annotations

import json
import os
from pathlib import Path

from pogrl.learner.artifacts import SUMMARY_FILE, write_json_atomic
from pogrl.learner.checkpoint import CHECKPOINT_FILE, REPLAY_FILE
from pogrl.services.runtime.launcher import clear_checkpoints, finish_summary, stopped_since, summary_stamp


def write_summary(run_dir: Path, stopped: bool, mtime_ns: int | None = None) -> None:
    write_json_atomic(run_dir / SUMMARY_FILE, {"global_samples": 512, "steps": 4096, "wall_s": 3.0,
                                               **({"stopped": True} if stopped else {})})
    if mtime_ns is not None:
        os.utime(run_dir / SUMMARY_FILE, ns=(mtime_ns, mtime_ns))


def test_only_a_stopped_summary_written_in_this_launch_means_stopped(tmp_path: Path) -> None:
    assert summary_stamp(tmp_path) is None
    assert not stopped_since(tmp_path, None)
    write_summary(tmp_path, stopped=True, mtime_ns=1_000_000_000)  # an earlier launch's
    stamp = summary_stamp(tmp_path)
    assert not stopped_since(tmp_path, stamp)
    write_summary(tmp_path, stopped=False, mtime_ns=2_000_000_000)  # this launch's, finished
    assert not stopped_since(tmp_path, stamp)
    write_summary(tmp_path, stopped=True, mtime_ns=3_000_000_000)  # this launch's, stopped
    assert stopped_since(tmp_path, stamp)


def test_a_stopped_summary_is_finished_with_the_wall_time_and_the_restarts(tmp_path: Path) -> None:
    write_summary(tmp_path, stopped=True)
    summary = finish_summary(tmp_path, 7.5, {"learner": 1, "router": 0})
    assert summary["stopped"] is True
    assert (summary["wall_s"], summary["learner_wall_s"]) == (7.5, 3.0)
    assert summary["restarts"] == {"learner": 1, "router": 0}
    assert json.loads((tmp_path / SUMMARY_FILE).read_text()) == summary


def test_a_fresh_run_clears_an_earlier_runs_checkpoints_only(tmp_path: Path) -> None:
    for name in (CHECKPOINT_FILE, REPLAY_FILE, "metrics.jsonl"):
        (tmp_path / name).write_text("old")
    clear_checkpoints(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.jsonl"]
