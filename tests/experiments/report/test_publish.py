"""Publishing copies what a report needs, thinned, and the copy reports the same table."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from pogrl.experiments import CELLS_FILE
from pogrl.experiments.report import load_experiment, rows
from pogrl.experiments.report.publish import CURVE_FIELDS, publish, thin_metrics
from tests.experiments.report.test_report import experiment  # noqa: F401  (the fixture)


def test_thinning_keeps_every_kth_record_and_the_last_with_curve_fields_only() -> None:
    lines = [json.dumps({"iteration": i, "global_samples": 10 * i, "loss/value": 1.0}) for i in range(1, 26)]
    kept = [json.loads(line) for line in thin_metrics([*lines, "not json"], 10)]
    assert [r["iteration"] for r in kept] == [1, 11, 21, 25]
    assert all(set(r) <= set(CURVE_FIELDS) for r in kept)


def test_thinning_a_thinned_file_changes_nothing() -> None:
    lines = [json.dumps({"iteration": i, "global_samples": 10 * i}) for i in range(1, 600)]
    once = thin_metrics(lines, 10)
    assert thin_metrics(once, 10) == once
    assert len(once) == 61  # 1, 11, ..., 591 and the last, 599


def test_records_without_iterations_are_thinned_by_position() -> None:
    lines = [json.dumps({"global_samples": 10 * i}) for i in range(25)]
    kept = [json.loads(line)["global_samples"] for line in thin_metrics(lines, 10)]
    assert kept == [0, 100, 200, 240]


def test_a_published_copy_reports_the_same_table(experiment: Path, tmp_path: Path) -> None:  # noqa: F811
    dest = tmp_path / "published"
    (experiment / "hopper" / "copos-guided" / "seed-0" / "policy.pt").write_bytes(b"weights")
    written = publish(experiment, dest, every=2)
    assert dest / CELLS_FILE in written
    assert not list(dest.rglob("policy.pt"))
    original, copy = rows(load_experiment(experiment)), rows(load_experiment(dest))
    def table(table_rows: list) -> list:  # type: ignore[type-arg]
        return [(r.group.task, r.group.method, r.stat) for r in table_rows]

    assert table(copy) == table(original)
    with pytest.raises(ValueError, match="every"):
        publish(experiment, dest, every=0)


def test_publishing_again_drops_runs_the_source_no_longer_has(experiment: Path, tmp_path: Path) -> None:  # noqa: F811
    dest = tmp_path / "published"
    publish(experiment, dest)
    stale = dest / "hopper" / "copos-guided" / "seed-7"  # published once, gone from the source since
    stale.mkdir()
    (stale / "summary.json").write_text((dest / "hopper" / "copos-guided" / "seed-0" / "summary.json").read_text())
    (dest / "report").mkdir()
    (dest / "report" / "table.md").write_text("kept")
    other = dest / "another-task" / "copos-guided" / "seed-0"  # another experiment's, published beside it
    other.mkdir(parents=True)
    (other / "summary.json").write_text("{}")
    before = rows(load_experiment(dest))
    publish(experiment, dest)
    assert not stale.exists()
    assert (dest / "report" / "table.md").read_text() == "kept"
    assert (other / "summary.json").is_file()
    shutil.rmtree(dest / "another-task")
    after = {(r.group.task, r.group.method): r.stat.n for r in rows(load_experiment(dest))}
    assert after == {(r.group.task, r.group.method): r.stat.n for r in rows(load_experiment(experiment))}
    assert sum(r.stat.n for r in before) == sum(after.values()) + 1  # the old copy was counted before
