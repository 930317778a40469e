"""The learner takes its mixing schedule from the scheduler's broadcast: it starts with the run's own, adopts a
broadcast one at the first iteration >= its from_iteration, and rejects and counts a forged mixing state."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import msgpack
import msgspec
import pytest

from pogrl.core import Subscription
from pogrl.learner.checkpoint import CHECKPOINT_FILE, load_checkpoint, save_checkpoint
from pogrl.proto import PROTOCOL_MAJOR, Decoder, Keys, MixingState, ScheduleSpec, encode
from pogrl.scheduler import ConstantSchedule, LinearSchedule
from pogrl.scheduler.schedules import schedule_spec, schedule_to_dict
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import build_config
from pogrl.services.roles.learner_service import LearnerService

CONFIG = build_config({"task": "cartpole", "mask": "1,3", "obs": "guided", "steps": 2000, "n_mix": 1000,
                       "ppo": {"hidden": [8]}})
KEYS = Keys(CONFIG.run_id)
PARTIAL_FROM_3 = schedule_spec(ConstantSchedule(1.0), 3)


def mixing(schedule: ScheduleSpec | None, **fields: Any) -> MixingState:
    values: dict[str, Any] = {"seq": 1, "global_samples": 100, "target_samples": CONFIG.steps, "iteration": 1,
                              "policy_version": 1, "p_partial": 0.1, "phase": "training", "paused": False,
                              "accepting": True, "schedule": schedule}
    values.update(fields)
    return MixingState(v=PROTOCOL_MAJOR, run_id=CONFIG.run_id, **values)


class Learner:
    """A learner service and its mixing inbox, fed by a scheduler's stand-in on the same memory bus."""

    def __init__(self, run_dir: Path | None = None, resume: bool = False) -> None:
        hub = MemoryHub()
        self.bus, self.scheduler = MemoryBus(hub), MemoryBus(hub)
        self.service = LearnerService(self.bus, CONFIG, run_dir, resume=resume)
        self.inbox: Subscription = self.bus.subscribe(KEYS.mixing)
        self.decoder = Decoder(MixingState)

    def receive(self, *payloads: bytes) -> None:
        for payload in payloads:
            self.scheduler.publish(KEYS.mixing, payload)
        self.service._take_mixing(self.inbox, self.decoder)

    def iteration_done(self) -> float:
        """As if an iteration completed: the record's p_partial (the next batch's)."""
        self.service.core.counters.iteration += 1
        metrics: dict[str, Any] = {"iteration": self.service.core.counters.iteration}
        self.service._publish_iteration(metrics)
        return float(metrics["mix/p_partial"])

    def close(self) -> None:
        self.bus.close()
        self.scheduler.close()


@pytest.fixture
def learner() -> Iterator[Learner]:
    running = Learner()
    yield running
    running.close()


def test_the_run_own_schedule_until_a_broadcast_says_otherwise(learner: Learner) -> None:
    assert learner.service.schedule == LinearSchedule(1000)
    learner.receive(encode(mixing(schedule_spec(LinearSchedule(1000), 0))))  # the scheduler's first: the same
    assert learner.service._pending_schedule is None
    learner.receive(encode(mixing(None)))  # a scheduler older than minor 7 changes nothing
    assert learner.service.schedule == LinearSchedule(1000)


def test_a_broadcast_schedule_is_adopted_only_from_its_iteration(learner: Learner) -> None:
    learner.service.core.counters.accepted_samples = 100
    learner.service.core.counters.iteration = 1
    learner.receive(encode(mixing(PARTIAL_FROM_3)))
    assert learner.service.schedule == LinearSchedule(1000)  # iteration 1: not yet
    assert learner.iteration_done() == pytest.approx(0.1)  # iteration 2: still the run's own, at 100 samples
    assert learner.service.schedule == LinearSchedule(1000)
    assert learner.iteration_done() == 1.0  # iteration 3: the broadcast one
    assert learner.service.schedule == ConstantSchedule(1.0)
    assert learner.service.summary()["p_partial_final"] == 1.0


def test_a_late_broadcast_is_adopted_at_once_and_a_newer_one_replaces_a_pending_one(learner: Learner) -> None:
    learner.service.core.counters.iteration = 5
    learner.receive(encode(mixing(PARTIAL_FROM_3)))  # the learner is past iteration 3 already
    assert learner.service.schedule == ConstantSchedule(1.0)
    later = schedule_spec(LinearSchedule(4000), 7)
    learner.receive(encode(mixing(later)), encode(mixing(PARTIAL_FROM_3)))  # the newest one wins
    assert learner.service._pending_schedule is None  # the one in force again: nothing pending
    learner.receive(encode(mixing(later)))
    assert learner.iteration_done() == 1.0  # iteration 6
    assert learner.iteration_done() == pytest.approx(0.0)  # iteration 7: LinearSchedule(4000) at 0 samples
    assert learner.service.schedule == LinearSchedule(4000)


def _raw_with(schedule: dict[str, Any]) -> bytes:
    return msgpack.packb({**msgpack.unpackb(encode(mixing(None))), "schedule": schedule})


def test_a_forged_mixing_state_is_rejected_and_counted_never_raised(learner: Learner) -> None:
    learner.service.core.counters.iteration = 5
    forged = [
        (encode(mixing(PARTIAL_FROM_3, target_samples=10**9)), "counter"),  # another budget
        (encode(mixing(PARTIAL_FROM_3, global_samples=10**9)), "counter"),  # past what the learner can reach
        (_raw_with({"kind": "ExponentialSchedule", "from_iteration": 0, "n_mix": 10, "rate": 1e6}), "schema"),
        (_raw_with({"kind": "LinearSchedule", "from_iteration": 0, "n_mix": 10, "value": 1.0}), "schema"),
        (_raw_with({"kind": "LinearSchedule", "from_iteration": -1, "n_mix": 10}), "schema"),
        (encode(msgspec.structs.replace(mixing(PARTIAL_FROM_3), run_id="other")), "unknown_run"),
        (b"\xc1 not msgpack", "malformed"),
    ]
    learner.receive(*(payload for payload, _ in forged))
    assert learner.service.schedule == LinearSchedule(1000)  # none of them taken
    assert learner.service._pending_schedule is None
    expected: dict[str, int] = {}
    for _, reason in forged:
        expected[reason] = expected.get(reason, 0) + 1
    assert dict(learner.service.rejections.counts) == expected
    assert {k: learner.service.core.counters.dropped[k] for k in expected} == expected  # in reports and stats


def test_a_checkpoint_no_longer_holds_the_schedule_and_an_older_one_that_does_still_loads(tmp_path: Path) -> None:
    first = Learner(tmp_path)
    try:
        first.service.checkpoint()
    finally:
        first.close()
    state = load_checkpoint(tmp_path / CHECKPOINT_FILE)
    assert "schedule" not in state
    state["schedule"] = {"current": schedule_to_dict(ConstantSchedule(1.0)), "pending": None}  # as before
    save_checkpoint(tmp_path / CHECKPOINT_FILE, state)
    resumed = Learner(tmp_path, resume=True)
    try:
        assert resumed.service.schedule == LinearSchedule(1000)  # ignored: the next MixingState says
        resumed.receive(encode(mixing(schedule_spec(ConstantSchedule(1.0), 2))))
        assert resumed.service.schedule == LinearSchedule(1000)  # resumed at iteration 0: from iteration 2 on
        resumed.receive(encode(mixing(schedule_spec(ConstantSchedule(1.0), 0))))
        assert resumed.service.schedule == ConstantSchedule(1.0)
    finally:
        resumed.close()
