"""One actor ten times slower than the others (`pogrl actor --slowdown 10`, real processes over real
Zenoh): SAC keeps its update-to-data ratio and, paced by the scheduler's credits, never lets the data
run more than `sac.max_ahead_steps` (plus less than one step at the budget's end) ahead of the updates,
with one actor or three; on-policy learners accept nothing over `max_policy_lag`."""

from __future__ import annotations

import json
import math
import subprocess
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import pytest
import yaml

from pogrl.core import Subscription
from pogrl.proto import Decoder, Keys, SampleReport
from pogrl.proto.codec import chunk_decoder
from pogrl.services.bus.zenoh_bus import connect_when_ready
from pogrl.services.config.settings import BusSettings
from tests.integration.open_bus import free_port
from tests.integration.processes import pogrl_command, stop_all, wait_for

ACTORS, ENVS, CHUNK_ROWS = 3, 2, 16
SLOW = "actor-2"
SAC: dict[str, Any] = {
    "task": "gym:Pendulum-v1", "algo": "sac", "obs": "full", "steps": 1000,
    "sac": {"hidden": [16, 16], "batch_size": 32, "learning_starts": 200, "iteration_updates": 200,
            "max_ahead_steps": 100}}
PPO: dict[str, Any] = {
    "task": "cartpole", "algo": "ppo", "obs": "full", "steps": 2048, "max_policy_lag": 1,
    "ppo": {"batch_steps": 512, "minibatches": 4, "epochs": 1}}


class ChunkLog:
    """What every actor published, as the test sees it on the bus."""

    def __init__(self, subscription: Subscription, run_id: str) -> None:
        self.subscription, self.run_id = subscription, run_id
        self.samples: Counter[str] = Counter()
        self.versions: dict[str, set[int]] = defaultdict(set)

    def drain(self) -> None:
        for sample in self.subscription.inbox.drain():
            chunk = chunk_decoder().decode(sample.payload, self.run_id)  # chunks or bulks
            self.samples[chunk.actor_id] += chunk.n_new
            self.versions[chunk.actor_id].add(chunk.policy_version)


class ReportLog:
    """Every SampleReport: (accepted_samples, sample_limit), one instant of the learner each."""

    def __init__(self, subscription: Subscription, run_id: str) -> None:
        self.subscription, self.run_id = subscription, run_id
        self.reports: list[tuple[int, int | None]] = []

    def drain(self) -> None:
        for sample in self.subscription.inbox.drain():
            report = Decoder(SampleReport).decode(sample.payload, self.run_id)
            self.reports.append((report.accepted_samples, report.sample_limit))


def run_with_a_slow_actor(tmp_path: Path, settings: dict[str, Any], actors: int = ACTORS) -> tuple[
        list[dict[str, Any]], dict[str, Any], ChunkLog, ReportLog]:
    run_id = f"slow-{settings['algo']}"
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    config = tmp_path / "run.yaml"
    config.write_text(yaml.safe_dump({"run_id": run_id, "actors": actors, "envs_per_actor": ENVS,
                                      "chunk_rows": CHUNK_ROWS, "mixing_interval_s": 0.2, **settings}))
    run_dir = tmp_path / "run"
    common = ["--config", str(config), "--connect", endpoint]
    procs = [subprocess.Popen(pogrl_command("router", "--listen", endpoint), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    bus = connect_when_ready(BusSettings(mode="client", connect=[endpoint]), lambda: procs[0].poll() is None)
    log = ChunkLog(bus.subscribe(Keys(run_id).all_chunks), run_id)
    reports = ReportLog(bus.subscribe(Keys(run_id).report), run_id)
    try:
        roles = [["scheduler"], ["learner", "--run-dir", str(run_dir)]]
        roles += [["actor", "--index", str(i), *(["--slowdown", "10"] if f"actor-{i}" == SLOW else [])]
                  for i in range(actors)]
        for args in roles:
            procs.append(subprocess.Popen(pogrl_command(*args, *common), stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL))
        summary = run_dir / "summary.json"

        def finished() -> bool:
            log.drain()
            reports.drain()
            return summary.exists()

        started = time.monotonic()
        wait_for(lambda: finished() or bool(log.samples), 120, "a first chunk")
        first_chunk = time.monotonic()
        wait_for(finished, 120, "the run to finish")
        print(f"timing: first chunk after {first_chunk - started:.1f} s, run done {time.monotonic() - first_chunk:.1f} "
              "s later")
        assert all(p.poll() is None or p.returncode == 0 for p in procs)
        records = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
        names = [f"actor-{i}" for i in range(actors)]
        slow = f"{SLOW} of {actors} actors with --slowdown 10" if SLOW in names else f"{actors} actor(s), none slowed"
        print(f"injected: {slow}; observed samples per actor {dict(sorted(log.samples.items()))}")
        return records, json.loads(summary.read_text()), log, reports
    finally:
        bus.close()
        stop_all(procs)


def assert_much_slower(log: ChunkLog, factor: int) -> None:
    """The slow actor contributed less than 1/factor of a fast one's mean share. Not of every fast one's:
    a fast actor whose process starts late on a loaded machine gets less of the run (CI beside two
    training runs saw 220 and 668 samples from the fast two, 112 from the slow one)."""
    fast = [n for actor, n in log.samples.items() if actor != SLOW]
    assert len(fast) == ACTORS - 1
    assert all(n > 0 for n in fast)
    assert 0 < log.samples[SLOW] * factor < sum(fast) / len(fast)


@pytest.mark.parametrize("actors", [pytest.param(1, marks=pytest.mark.slow), ACTORS])  # 1: for comparison
def test_sac_keeps_its_update_to_data_ratio_with_a_slow_actor(tmp_path: Path, actors: int) -> None:
    records, summary, log, reports = run_with_a_slow_actor(tmp_path, SAC, actors)
    starts, max_ahead = SAC["sac"]["learning_starts"], SAC["sac"]["max_ahead_steps"]
    bound = max_ahead + ENVS - 1  # credits: the window, plus less than one step at the budget's end; not K
    ahead = [r["global_samples"] - starts - r["updates"] for r in records]  # updates_per_step 1
    # every report is one instant: sample_limit = learning_starts + max_ahead + updates while below the budget
    paced = [(accepted, limit) for accepted, limit in reports.reports if limit is not None and limit < SAC["steps"]]
    ahead_at_reports = [accepted - (limit - max_ahead) for accepted, limit in paced]
    past_limit = max(accepted - limit for accepted, limit in reports.reports if limit is not None)
    print(f"observed: env steps ahead of the updates at each iteration {ahead}; over {len(paced)} reports at most "
          f"{max(ahead_at_reports)} ahead and {past_limit} past the sample limit (bound {bound}, for any number of "
          f"actors; without credits it was {max_ahead} + {actors * ENVS} x (chunk_rows + round-trip steps)); final "
          f"{summary['global_samples']} samples, {records[-1]['updates']} updates")
    if actors > 1:  # SAC here is learner-bound: the fast actors wait for credit while the slow one spends its
        assert_much_slower(log, 2)  # share, so it contributes more than a tenth (about a quarter of a fast one)
    assert all(0 <= a <= bound for a in ahead)  # never ahead of the data; behind by at most the bound
    assert paced
    assert max(ahead_at_reports) <= bound
    assert past_limit <= ENVS - 1
    assert records[-1]["updates"] == math.floor(summary["global_samples"] - starts)  # exactly 1 per step in all
    assert summary["global_samples"] == sum(log.samples.values())  # every sample sent was accepted, once


def test_on_policy_accepts_nothing_over_max_policy_lag_with_a_slow_actor(tmp_path: Path) -> None:
    records, summary, log, _ = run_with_a_slow_actor(tmp_path, PPO)
    lags = [(r["policy_lag/mean"], r["policy_lag/max"]) for r in records]
    print(f"observed: policy lag (mean, max) per iteration {lags}; dropped {summary['dropped']}; versions acted "
          f"by {SLOW}: {sorted(log.versions[SLOW])}")
    assert_much_slower(log, 4)  # about a tenth of a fast actor's share (pauses hit all alike)
    assert all(r["policy_lag/max"] <= PPO["max_policy_lag"] for r in records)
    assert sum(r["batch_samples"] for r in records) == summary["global_samples"]  # accepted means trained
    assert summary["global_samples"] <= sum(log.samples.values())  # the rest was dropped, and counted
    assert summary["iterations"] == summary["policy_version"] == len(records)
