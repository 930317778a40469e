"""The learner keeps what a run has: a checkpoint at start, by time between iterations, and on the way out
(a signal's stop); a `stop` command also leaves the policy and a summary marked stopped, and the run
resumes from there to its budget (services on threads over the in-memory bus)."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from pogrl.learner.artifacts import SUMMARY_FILE
from pogrl.learner.checkpoint import CHECKPOINT_FILE, load_checkpoint
from pogrl.policy.files import POLICY_FILE
from pogrl.proto import PROTOCOL_MAJOR, Command, Keys, encode
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import RunConfig, build_config, dump_config
from pogrl.services.roles.actor_service import ActorService
from pogrl.services.roles.learner_service import LearnerService
from pogrl.services.roles.scheduler_service import SchedulerService
from pogrl.services.runtime.launcher import resume_config, train_in_process

STEPS, CHUNK = 1536, 16
BASE = {"task": "cartpole", "mask": "1,3", "obs": "guided", "steps": STEPS, "actors": 1, "envs_per_actor": 2,
        "chunk_rows": CHUNK, "ppo": {"batch_steps": 128, "minibatches": 2, "epochs": 1}, "mixing_interval_s": 0.05}


def wait_for(condition: Callable[[], bool], what: str, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.02)  # polling period of a deadline wait


def iterations(run_dir: Path) -> int:
    path = run_dir / "metrics.jsonl"
    return len(path.read_text().splitlines()) if path.exists() else 0


class Services:
    """Scheduler, learner and actors on threads, each with its own stop event (a process each, in effect)."""

    def __init__(self, config: RunConfig, run_dir: Path) -> None:
        self.hub = MemoryHub()
        self.buses: list[MemoryBus] = []
        self.learner = LearnerService(self.bus(), config, run_dir)
        services: list[Any] = [SchedulerService(self.bus(), config, run_dir=run_dir), self.learner]
        services += [ActorService(self.bus(), config, f"actor-{i}", i) for i in range(config.actors)]
        self.stops = [threading.Event() for _ in services]
        self.threads = [threading.Thread(target=service.run, args=(stop,), daemon=True)
                        for service, stop in zip(services, self.stops, strict=True)]
        self.learner_stop = self.stops[1]

    def bus(self) -> MemoryBus:
        self.buses.append(MemoryBus(self.hub))
        return self.buses[-1]

    def send_stop(self) -> None:
        command = Command(v=PROTOCOL_MAJOR, run_id=self.learner.config.run_id, command="stop", issued_by="test")
        self.bus().publish(Keys(self.learner.config.run_id).command, encode(command), reliable=True)

    def close(self) -> None:
        for stop in self.stops:
            stop.set()
        for thread in self.threads:
            thread.join(timeout=60)
        for bus in self.buses:
            bus.close()


@contextmanager
def running(config: RunConfig, run_dir: Path) -> Iterator[Services]:
    services = Services(config, run_dir)
    for thread in services.threads:
        thread.start()
    try:
        yield services
    finally:
        services.close()


def test_a_stop_command_leaves_a_checkpoint_a_policy_and_a_stopped_summary_then_resume_finishes(
        tmp_path: Path) -> None:
    config = build_config(BASE)
    dump_config(config, tmp_path / "config.yaml")
    with running(config, tmp_path) as services:
        wait_for(lambda: iterations(tmp_path) >= 3, "three iterations")
        services.send_stop()
        services.threads[1].join(timeout=60)
        assert not services.threads[1].is_alive()
        assert services.learner.stop_requested
    summary = json.loads((tmp_path / SUMMARY_FILE).read_text())
    saved = load_checkpoint(tmp_path / CHECKPOINT_FILE)["counters"]
    assert summary["stopped"] is True
    assert 0 < summary["global_samples"] < STEPS
    assert summary["global_samples"] == saved["accepted_samples"]  # what a resumed run goes on from
    assert summary["iterations"] == saved["iteration"] >= 3
    assert (tmp_path / POLICY_FILE).exists()
    resumed = train_in_process(resume_config(tmp_path), tmp_path, resume=True)
    assert "stopped" not in resumed
    assert STEPS <= resumed["global_samples"] < STEPS + CHUNK
    lines = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    assert [r["iteration"] for r in lines] == list(range(1, resumed["iterations"] + 1))
    assert sum(r["batch_samples"] for r in lines) == resumed["global_samples"]  # no sample counted twice


def test_a_signal_stop_writes_a_checkpoint_but_no_summary(tmp_path: Path) -> None:
    with running(build_config(BASE), tmp_path) as services:
        wait_for(lambda: iterations(tmp_path) >= 2, "two iterations")
        services.learner_stop.set()  # what SIGTERM does
        services.threads[1].join(timeout=60)
        done = services.learner.core.counters.iteration
    assert load_checkpoint(tmp_path / CHECKPOINT_FILE)["counters"]["iteration"] == done
    assert not (tmp_path / SUMMARY_FILE).exists()


def test_the_learner_checkpoints_at_start_and_by_time_between_iterations(tmp_path: Path) -> None:
    config = build_config({**BASE, "checkpoint_interval_s": 0.2})
    bus = MemoryBus(MemoryHub())
    learner = LearnerService(bus, config, tmp_path)
    stop = threading.Event()
    thread = threading.Thread(target=learner.run, args=(stop,), daemon=True)
    path = tmp_path / CHECKPOINT_FILE
    thread.start()
    try:
        wait_for(path.exists, "the checkpoint at start")
        first = path.stat().st_mtime_ns
        wait_for(lambda: path.stat().st_mtime_ns != first, "a checkpoint by time, with no iteration")
        assert load_checkpoint(path)["counters"]["iteration"] == 0
    finally:
        stop.set()
        thread.join(timeout=60)
        bus.close()
