"""The API over a run directory (`pogrl dashboard RUN_DIR`): status, records and timeline from the files,
a running run's appended lines picked up, bad lines counted, never raised."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from typer.testing import CliRunner

from pogrl.cli.main import app as cli
from pogrl.services.roles.api.run_dir import RunDirError, RunDirService
from pogrl.services.roles.api.schemas import StatusResponse

from .run_files import ITERATIONS, N_MIX, record, summary, write_run


def client(run_dir: Path) -> TestClient:
    return TestClient(RunDirService(run_dir).app)


def append(run_dir: Path, text: str) -> None:
    with (run_dir / "metrics.jsonl").open("a") as handle:
        handle.write(text)


def test_a_finished_run_reads_as_done_with_its_summary(tmp_path: Path) -> None:
    api = client(write_run(tmp_path))
    status = StatusResponse.model_validate(api.get("/api/v1/status").json())
    expected = summary()
    assert (status.phase, status.iteration, status.global_samples, status.n_mix) == ("done", ITERATIONS, N_MIX, N_MIX)
    assert (status.episodes, status.dropped, status.duplicates) == (96, {"policy_lag": 8}, 1)
    assert status.return_last40 == pytest.approx(expected["return_last40"])
    assert (status.samples_per_s, status.updates_per_s, status.actors) == (0.0, 0.0, [])
    assert status.return_last40_by_view.partial == pytest.approx(record(ITERATIONS)["return_last40/partial"])
    records = api.get("/api/v1/metrics").json()["records"]
    assert [r["iteration"] for r in records] == list(range(1, ITERATIONS + 1))
    assert records[3]["policy/entropy"] == pytest.approx(0.65)
    points = api.get("/api/v1/timeline").json()["points"]
    assert len(points) == ITERATIONS
    # the records are half a second apart (time/wall_s): 256 samples and one update each
    assert points[-1]["samples_per_s"] == pytest.approx(512.0)
    assert points[-1]["updates_per_s"] == pytest.approx(2.0)
    assert points[-1]["time"] - points[0]["time"] == pytest.approx(0.5 * (ITERATIONS - 1))


def test_a_running_run_moves_and_bad_lines_are_counted(tmp_path: Path) -> None:
    run_dir = write_run(tmp_path, iterations=4, finished=False)
    api = client(run_dir)
    status = api.get("/api/v1/status").json()
    assert (status["phase"], status["iteration"], status["rejected"]) == ("training", 4, {})
    append(run_dir, "not json\n" + json.dumps({"global_samples": 1}) + "\n" + json.dumps(record(5)) + "\n")
    append(run_dir, json.dumps(record(6))[:20])  # a line still being written
    status = api.get("/api/v1/status").json()
    assert (status["iteration"], status["rejected"]) == (5, {"malformed_record": 2})
    append(run_dir, json.dumps(record(6))[20:] + "\n")
    assert api.get("/api/v1/metrics?since=4").json()["last_iteration"] == 6
    (run_dir / "summary.json").write_text("{")
    assert api.get("/api/v1/status").json()["rejected"]["malformed_summary"] == 1
    (run_dir / "summary.json").write_text(json.dumps(summary()))
    assert api.get("/api/v1/status").json()["phase"] == "done"


def test_a_resumed_run_whose_records_were_truncated_is_read_again(tmp_path: Path) -> None:
    run_dir = write_run(tmp_path, iterations=6, finished=False)
    api = client(run_dir)
    assert api.get("/api/v1/metrics").json()["last_iteration"] == 6
    write_run(tmp_path, iterations=3, finished=False)
    records = api.get("/api/v1/metrics").json()["records"]
    assert [r["iteration"] for r in records] == [1, 2, 3]


def test_control_is_refused_without_a_bus(tmp_path: Path) -> None:
    response = client(write_run(tmp_path)).post("/api/v1/control", json={"command": "pause"})
    assert response.status_code == 403


def test_a_directory_without_a_config_is_refused(tmp_path: Path) -> None:
    with pytest.raises(RunDirError, match=r"no config\.yaml"):
        RunDirService(tmp_path)
    done = CliRunner().invoke(cli, ["dashboard", str(tmp_path / "missing")])
    assert done.exit_code == 2
    assert "is not a directory" in done.output
