"""The history probe end to end: CartPole without its velocities, which two frames give back."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pogrl.actor.tasks import make_task
from pogrl.cli.main import app
from pogrl.experiments.report.history_probe import HistoryProbe, columns, probe
from pogrl.learner.recoverability import ProbeSettings
from pogrl.services.config.settings import build_config
from pogrl.services.runtime.launcher import train_in_process

QUICK = ProbeSettings(epochs=3, hidden=(16,))


@pytest.fixture(scope="module")
def cartpole_probe() -> HistoryProbe:
    return probe(make_task("cartpole", "1,3"), None, None, 3000, QUICK)


def test_the_history_recovers_velocities_the_newest_frame_lacks(cartpole_probe: HistoryProbe) -> None:
    assert [e.dim for e in cartpole_probe.entries] == [1, 3]
    assert all(e.std > 0 for e in cartpole_probe.entries)
    for entry in cartpole_probe.entries:
        assert entry.r2["history/linear"] > 0.9  # a position difference is a velocity
        assert entry.r2["history/linear"] > entry.r2["frame/linear"] + 0.25


def test_every_step_of_a_mask_is_hidden_and_counted(cartpole_probe: HistoryProbe) -> None:
    assert cartpole_probe.steps >= 3000
    assert cartpole_probe.hidden_steps == cartpole_probe.steps
    assert cartpole_probe.behaviour == "random"
    assert cartpole_probe.history_length == 4
    assert cartpole_probe.mean_return > 0


def test_the_table_has_a_row_per_hidden_entry_and_a_mean(cartpole_probe: HistoryProbe) -> None:
    lines = cartpole_probe.markdown().splitlines()
    rows = [line for line in lines if line.startswith("| dim ") or line.startswith("| mean")]
    assert [row.split(" | ")[0] for row in rows] == ["| dim 1", "| dim 3", "| mean"]
    mean = cartpole_probe.mean_r2("history/linear")
    assert f"{mean:.3f}" in rows[-1]
    data = json.loads(json.dumps(cartpole_probe.as_dict()))
    assert set(data["mean_r2"]) == set(columns())


def test_a_view_that_hides_nothing_is_refused() -> None:
    with pytest.raises(ValueError, match="hid nothing"):
        probe(make_task("cartpole"), None, None, 100, QUICK)


def _invoke(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, ["probe", *args])
    return result.exit_code, result.output


def test_cli_writes_the_table_and_json(tmp_path: Path) -> None:
    out = tmp_path / "probe.json"
    code, output = _invoke("--task", "cartpole", "--mask", "1,3", "--steps", "500", "--epochs", "1",
                           "--history", "2", "--out", str(out))
    assert code == 0, output
    assert "| dim 1 |" in output
    assert "history of 2 frames" in output
    assert json.loads(out.read_text())["history_length"] == 2


@pytest.mark.parametrize(("args", "message"), [
    ((), "exactly one of --task and --run-dir"),
    (("--task", "cartpole", "--run-dir", "x"), "exactly one of --task and --run-dir"),
    (("--task", "cartpole"), "hid nothing"),
    (("--run-dir", "x", "--mask", "1"), "--mask goes with --task"),
])
def test_cli_refuses_bad_requests(args: tuple[str, ...], message: str) -> None:
    code, output = _invoke(*args)
    assert code == 2
    assert message in output


def test_cli_lets_a_trained_policy_act(tmp_path: Path) -> None:
    config = build_config({"task": "cartpole", "mask": "1,3", "algo": "ppo", "obs": "partial", "steps": 128,
                           "actors": 1, "envs_per_actor": 2, "chunk_rows": 16, "mixing_interval_s": 0.05,
                           "history_length": 3, "ppo": {"batch_steps": 64, "minibatches": 2, "epochs": 1}})
    train_in_process(config, tmp_path)
    code, output = _invoke("--run-dir", str(tmp_path), "--steps", "300", "--epochs", "1")
    assert code == 0, output
    assert f"behaviour {tmp_path}" in output
    assert "history of 3 frames" in output


def test_an_undefined_r2_is_null_in_the_json(cartpole_probe: HistoryProbe) -> None:
    entry = dataclasses.replace(cartpole_probe.entries[0], r2=dict.fromkeys(columns(), math.nan))
    data = dataclasses.replace(cartpole_probe, entries=[entry]).as_dict()
    assert set(data["entries"][0]["r2"].values()) == {None}
    assert set(data["mean_r2"].values()) == {None}
    json.dumps(data, allow_nan=False)
