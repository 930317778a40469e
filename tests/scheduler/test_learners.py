"""SchedulerCore over N >= 1 learners: the global counter is the sum of each learner id's latest count, each
with its own epoch and forward-only rule; iteration, version, accepting and done are the weights learner's.
Every broadcast carries the newest schedule the scheduler holds, with the iteration it applies from."""

from __future__ import annotations

from typing import Any

import msgspec
import pytest

from pogrl.proto import Decoder, ProtocolError, ScheduleSpec, encode
from pogrl.proto.messages import SCHEDULE_PARAMETERS
from pogrl.scheduler import ConstantSchedule, LinearSchedule, Schedule, SchedulerCore
from pogrl.scheduler.core import MAX_LEARNERS
from pogrl.scheduler.schedules import schedule_from_spec, schedule_spec, schedule_to_dict
from tests.scheduler.test_core import report
from tests.scheduler.test_persistence import SCHEDULES


def _core(**kwargs: Any) -> SchedulerCore:
    return SchedulerCore("run", 1000, LinearSchedule(500), **kwargs)


def test_two_learners_reports_sum_and_the_first_one_leads() -> None:
    core = _core()
    assert core.on_report(report(100, learner_id="a", iteration=1, policy_version=1))
    assert core.on_report(report(40, learner_id="b", iteration=5, policy_version=5, accepting=False))
    assert core.state.global_samples == 140
    assert (core.state.iteration, core.state.policy_version, core.state.accepting) == (1, 1, True)  # a's
    assert core.on_report(report(160, learner_id="a", iteration=1, policy_version=1))  # a's latest replaces its own
    assert core.state.global_samples == 200
    assert not core.on_report(report(30, learner_id="b", iteration=5, policy_version=5))  # b's late report
    assert core.state.global_samples == 200
    assert core.mixing_state().global_samples == 200


def test_the_weights_learner_leads_whoever_reports_first() -> None:
    core = _core(weights_learner="a")
    core.on_report(report(40, learner_id="b", iteration=5, policy_version=5, done=True))
    assert core.state.global_samples == 40
    assert not core.state.learner_seen  # nothing from the learner that publishes weights yet
    assert core.mixing_state().phase == "waiting"
    core.on_report(report(100, learner_id="a", iteration=2, policy_version=2))
    assert (core.state.global_samples, core.state.iteration, core.state.done) == (140, 2, False)


def test_epochs_are_per_learner() -> None:
    core = _core()
    core.on_report(report(600, learner_id="a", iteration=3, epoch=0))
    core.on_report(report(300, learner_id="b", iteration=3, epoch=2))
    assert core.on_report(report(400, learner_id="a", iteration=2, epoch=1))  # a resumed: behind, yet taken
    assert core.state.global_samples == 700
    assert not core.on_report(report(900, learner_id="b", iteration=9, epoch=1))  # b's old incarnation: ignored
    assert core.on_report(report(350, learner_id="b", iteration=3, epoch=2))
    assert core.state.global_samples == 750


def test_the_lead_batch_start_counts_the_others_when_it_began() -> None:
    core = _core(per_iteration=True)
    core.on_report(report(0, learner_id="a", iteration=0, iteration_start_samples=0))
    core.on_report(report(100, learner_id="b"))
    core.on_report(report(250, learner_id="a", iteration=1, iteration_start_samples=250))  # b has 100
    core.on_report(report(200, learner_id="b"))
    core.on_report(report(300, learner_id="a", iteration=1, iteration_start_samples=250))
    assert core.state.global_samples == 500
    assert core.p_partial() == pytest.approx(350 / 500)  # one value per batch: 250 + 100


def test_a_report_of_one_learner_too_many_is_refused() -> None:
    core = _core()
    for index in range(MAX_LEARNERS):
        core.on_report(report(1, learner_id=f"l{index}"))
    with pytest.raises(ProtocolError) as error:
        core.on_report(report(1, learner_id="one-more"))
    assert error.value.reason == "counter"
    assert core.state.global_samples == MAX_LEARNERS


def test_a_restored_core_keeps_each_learners_count() -> None:
    core = _core()
    core.on_report(report(600, learner_id="a", iteration=3))
    core.on_report(report(300, learner_id="b", iteration=1))
    restored = _core()
    restored.load_state_dict(core.state_dict())
    assert restored.state.global_samples == 900
    assert restored.on_report(report(500, learner_id="a", iteration=2))  # the first after a restore: the truth
    assert restored.state.global_samples == 800  # b's 300 kept, not lost until b reports
    assert restored.state.iteration == 2


def test_every_broadcast_carries_the_newest_schedule_and_when_it_applies() -> None:
    core = _core()
    assert core.mixing_state().schedule == schedule_spec(LinearSchedule(500), 0)  # the run's own
    core.on_report(report(100, iteration=2, policy_version=2))
    core.set_schedule(ConstantSchedule(1.0))
    pending = core.mixing_state()
    assert pending.schedule == schedule_spec(ConstantSchedule(1.0), 3)  # from the next iteration
    assert pending.p_partial == pytest.approx(100 / 500)  # not in force here yet
    core.on_report(report(150, iteration=3, policy_version=3))
    in_force = core.mixing_state()
    assert (in_force.p_partial, in_force.schedule) == (1.0, pending.schedule)
    restored = _core()
    restored.load_state_dict(core.state_dict())
    assert restored.mixing_state().schedule == pending.schedule  # its iteration survives a restart
    decoded = Decoder(type(in_force)).decode(encode(in_force), "run")
    assert decoded.schedule == pending.schedule


def test_a_schedule_the_protocol_cannot_carry_is_refused() -> None:
    core = _core()
    with pytest.raises(ValueError, match="cannot be broadcast"):
        core.set_schedule(LinearSchedule(2**60))
    assert core.mixing_state().schedule == schedule_spec(LinearSchedule(500), 0)
    with pytest.raises(ValueError, match="cannot be broadcast"):
        SchedulerCore("run", 1000, LinearSchedule(2**60))



@pytest.mark.parametrize("schedule", SCHEDULES, ids=lambda s: type(s).__name__)
def test_every_schedule_survives_the_wire(schedule: Schedule) -> None:
    spec = schedule_spec(schedule, 4)
    assert tuple(name for name in schedule_to_dict(schedule) if name != "kind") == SCHEDULE_PARAMETERS[spec.kind]
    back = msgspec.msgpack.decode(msgspec.msgpack.encode(spec), type=ScheduleSpec)
    assert (back, schedule_from_spec(back)) == (spec, schedule)
