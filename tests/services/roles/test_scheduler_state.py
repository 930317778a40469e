"""SchedulerService keeps its state in the run directory; a restarted one (resume) goes on from it."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest

from pogrl.core import Subscription
from pogrl.proto import PROTOCOL_MAJOR, Command, Decoder, Keys, MixingState, encode
from pogrl.scheduler.persistence import SCHEDULER_STATE_FILE, load_state
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import RunConfig, build_config
from pogrl.services.roles.scheduler_service import SchedulerService
from tests.integration.processes import wait_for
from tests.scheduler.test_core import report

CONFIG = build_config({"task": "cartpole", "obs": "guided", "steps": 10_000, "n_mix": 4000, "actors": 0,
                       "mixing_interval_s": 0.05})


def _mixing(subscription: Subscription, into: list[MixingState]) -> bool:
    for sample in subscription.inbox.drain():
        into.append(Decoder(MixingState).decode(sample.payload, "run"))
    return bool(into)


class Running:
    """A SchedulerService on a thread over a memory bus."""

    def __init__(self, hub: MemoryHub, config: RunConfig, run_dir: Path, resume: bool) -> None:
        self.bus, self.stop = MemoryBus(hub), threading.Event()
        self.service = SchedulerService(self.bus, config, run_dir=run_dir, resume=resume)
        self.thread = threading.Thread(target=self.service.run, args=(self.stop,), daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=10)
        self.bus.close()


def test_a_restarted_scheduler_goes_on_with_its_count_pause_and_schedule(tmp_path: Path) -> None:
    hub, keys = MemoryHub(), Keys("run")
    control = MemoryBus(hub)
    seen: list[MixingState] = []
    mixing = control.subscribe(keys.mixing)
    first = Running(hub, CONFIG, tmp_path, resume=False)
    try:
        control.publish(keys.report, encode(report(1000, iteration=4, policy_version=4)))
        wait_for(lambda: _mixing(mixing, seen) and seen[-1].global_samples == 1000, 10, "the count at 1000")
        control.publish(keys.command, encode(Command(v=PROTOCOL_MAJOR, run_id="run", command="set_schedule",
                                                     args={"n_mix": 8000}, issued_by="test")))
        wait_for(lambda: (s := load_state(tmp_path / SCHEDULER_STATE_FILE)) is not None and s["pending"], 10,
                 "the pending schedule saved")
        control.publish(keys.report, encode(report(2000, iteration=5, policy_version=5)))  # takes the schedule
        control.publish(keys.command, encode(Command(v=PROTOCOL_MAJOR, run_id="run", command="pause")))
        wait_for(lambda: _mixing(mixing, seen) and seen[-1].paused and seen[-1].global_samples == 2000, 10,
                 "the paused broadcast at 2000 samples")
    finally:
        first.close()
    before = seen[-1]
    assert before.p_partial == pytest.approx(2000 / 8000)
    saved = load_state(tmp_path / SCHEDULER_STATE_FILE)
    assert saved is not None
    assert (saved["global_samples"], saved["iteration"], saved["paused"]) == (2000, 5, True)

    seen.clear()
    second = Running(hub, CONFIG, tmp_path, resume=True)
    try:
        wait_for(lambda: _mixing(mixing, seen), 10, "the restarted scheduler's first broadcast")
        restored = seen[0]
        print(f"observed: before the restart {before.global_samples} samples, p_partial {before.p_partial}, "
              f"paused {before.paused}; first broadcast after it {restored.global_samples}, {restored.p_partial}, "
              f"paused {restored.paused}")
        assert (restored.global_samples, restored.iteration, restored.paused) == (2000, 5, True)
        assert restored.p_partial == pytest.approx(2000 / 8000)  # the commanded schedule, not the config's
        assert restored.seq > before.seq
        control.publish(keys.report, encode(report(2400, iteration=6, policy_version=6)))
        wait_for(lambda: _mixing(mixing, seen) and seen[-1].global_samples == 2400, 10, "the next report")
        assert seen[-1].p_partial == pytest.approx(2400 / 8000)
    finally:
        second.close()
        control.close()


def test_without_resume_the_state_file_is_started_afresh(tmp_path: Path) -> None:
    hub, keys = MemoryHub(), Keys("run")
    control = MemoryBus(hub)
    first = Running(hub, CONFIG, tmp_path, resume=False)
    try:
        control.publish(keys.report, encode(report(3000, iteration=3, policy_version=3)))
        wait_for(lambda: (s := load_state(tmp_path / SCHEDULER_STATE_FILE)) is not None
                 and s["global_samples"] == 3000, 10, "the state file at 3000")
    finally:
        first.close()
    seen: list[MixingState] = []
    mixing = control.subscribe(keys.mixing)
    fresh = Running(hub, CONFIG, tmp_path, resume=False)
    try:
        wait_for(lambda: _mixing(mixing, seen), 10, "a broadcast")
        assert seen[0].global_samples == 0
        control.publish(keys.report, encode(report(10, iteration=0, policy_version=0)))
        wait_for(lambda: (s := load_state(tmp_path / SCHEDULER_STATE_FILE)) is not None
                 and s["global_samples"] == 10, 10, "the state file of the new run")
    finally:
        fresh.close()
        control.close()


def test_a_forged_report_moves_no_counter_and_is_never_saved(tmp_path: Path) -> None:
    """2**64 - 1 samples, and a "done" before the budget: rejected, counted, and not in the state file."""
    hub, keys = MemoryHub(), Keys("run")
    control = MemoryBus(hub)
    seen: list[MixingState] = []
    mixing = control.subscribe(keys.mixing)
    running = Running(hub, CONFIG, tmp_path, resume=False)
    try:
        control.publish(keys.report, encode(report(1000, iteration=4, policy_version=4)))
        control.publish(keys.report, encode(report(2**64 - 1, iteration=5, policy_version=5)))
        control.publish(keys.report, encode(report(2000, iteration=5, policy_version=5, done=True)))
        control.publish(keys.report, encode(report(1500, iteration=5, policy_version=5)))  # honest, after them
        wait_for(lambda: _mixing(mixing, seen) and seen[-1].global_samples == 1500, 10, "the honest count")
        wait_for(lambda: running.service.rejections.counts["counter"] == 2, 10, "both forgeries counted")
    finally:
        running.close()
    assert all(m.global_samples <= 1500 and m.phase != "done" for m in seen)
    saved = load_state(tmp_path / SCHEDULER_STATE_FILE)
    assert saved is not None
    assert saved["global_samples"] == 1500
