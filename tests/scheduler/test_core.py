"""SchedulerCore: the global counter only moves forward; the broadcast state follows the reports."""

from __future__ import annotations

from typing import Any

import pytest

from pogrl.proto import PROTOCOL_MAJOR, SampleReport
from pogrl.scheduler import LinearSchedule, SchedulerCore, make_schedule


def report(accepted: int, **fields: Any) -> SampleReport:
    values: dict[str, Any] = {
        "learner_id": "learner", "iteration": 0, "policy_version": 0, "accepting": True, "done": False,
        "episodes": 0, "return_last40": None, "dropped": {}, "duplicates": 0,
    }
    values.update(fields)
    return SampleReport(v=PROTOCOL_MAJOR, run_id="run", accepted_samples=accepted, **values)


def _core(target: int = 1000) -> SchedulerCore:
    return SchedulerCore("run", target, LinearSchedule(target // 2))


def test_report_moves_the_counter_and_says_when_changed() -> None:
    core = _core()
    assert core.on_report(report(100))
    assert core.state.global_samples == 100
    assert not core.on_report(report(100))  # the same report again: nothing changed
    assert core.on_report(report(300, iteration=1, policy_version=1))
    assert (core.state.global_samples, core.state.iteration, core.state.policy_version) == (300, 1, 1)


def test_old_report_never_moves_the_counter_back() -> None:
    core = _core()
    core.on_report(report(500, iteration=2, policy_version=2))
    assert not core.on_report(report(200, iteration=1, policy_version=1, accepting=False))
    assert (core.state.global_samples, core.state.iteration, core.state.policy_version) == (500, 2, 2)
    assert core.state.accepting


def test_p_partial_follows_the_schedule_of_global_samples() -> None:
    core = _core(1000)
    assert core.p_partial() == 0.0
    core.on_report(report(250))
    assert core.p_partial() == pytest.approx(0.5)
    assert core.mixing_state().p_partial == pytest.approx(0.5)
    core.on_report(report(900))
    assert core.p_partial() == 1.0
    constant = SchedulerCore("run", 1000, make_schedule("partial", 1000))
    assert constant.mixing_state().p_partial == 1.0


def test_mixing_state_seq_and_phases() -> None:
    core = _core(1000)
    first = core.mixing_state()
    assert first.phase == "waiting"
    assert not first.accepting  # nobody to accept samples yet
    assert (first.run_id, first.target_samples, first.global_samples) == ("run", 1000, 0)
    core.on_report(report(0))
    second = core.mixing_state()
    assert second.phase == "training"
    assert second.accepting
    core.on_report(report(400, accepting=False))
    third = core.mixing_state()
    assert not third.accepting  # the learner is updating
    core.on_report(report(1000, iteration=3, policy_version=3, accepting=True, done=True))
    last = core.mixing_state()
    assert last.phase == "done"
    assert not last.accepting  # done overrides the report's accepting
    assert (last.iteration, last.policy_version, last.global_samples) == (3, 3, 1000)
    seqs = [m.seq for m in (first, second, third, last)]
    assert seqs == sorted(set(seqs))
    assert core.mixing_state().seq > last.seq  # every broadcast, even an unchanged one


def test_pause_and_resume() -> None:
    core = _core()
    assert not core.mixing_state().paused
    assert core.set_paused(True)
    assert not core.set_paused(True)
    assert core.mixing_state().paused
    core.on_report(report(10))
    assert core.mixing_state().paused  # a report does not unpause
    assert core.set_paused(False)
    assert not core.mixing_state().paused


def test_on_policy_p_partial_is_one_value_per_batch_and_survives_a_restart() -> None:
    core = SchedulerCore("run", 1000, LinearSchedule(500), per_iteration=True)
    running = _core()  # off-policy: p follows the running count
    for c in (core, running):
        c.on_report(report(120))  # samples of the first batch arrive
    assert core.p_partial() == 0.0
    assert running.p_partial() == pytest.approx(120 / 500)
    core.on_report(report(250, iteration=1, policy_version=1))  # the first batch is done: 250 samples
    core.on_report(report(400, iteration=1, policy_version=1))  # the second batch fills
    assert core.p_partial() == pytest.approx(250 / 500)
    restored = SchedulerCore("run", 1000, LinearSchedule(500), per_iteration=True)
    restored.load_state_dict(core.state_dict())
    assert restored.p_partial() == pytest.approx(250 / 500)
    restored.on_report(report(400, iteration=1, policy_version=1))  # the resumed learner's first report
    assert restored.p_partial() == pytest.approx(250 / 500)
    restored.on_report(report(510, iteration=2, policy_version=2))
    assert restored.p_partial() == pytest.approx(1.0)


def test_a_scheduler_restored_an_iteration_behind_takes_the_batch_start_the_learner_reports() -> None:
    """The saved state is at iteration 1 (batch from 250); the learner is already 60 samples into
    iteration 2, whose batch began at 500. An older learner (no iteration_start_samples) leaves the
    scheduler to guess from the first report it sees, which is mid-batch here."""
    core = SchedulerCore("run", 1000, LinearSchedule(1000), per_iteration=True)
    core.on_report(report(250, iteration=1, policy_version=1, iteration_start_samples=250))
    saved = core.state_dict()
    restored = SchedulerCore("run", 1000, LinearSchedule(1000), per_iteration=True)
    restored.load_state_dict(saved)
    restored.on_report(report(560, iteration=2, policy_version=2, iteration_start_samples=500))
    assert restored.p_partial() == pytest.approx(0.5)
    restored.on_report(report(700, iteration=2, policy_version=2, iteration_start_samples=500))
    assert restored.p_partial() == pytest.approx(0.5)  # one value per batch
    guessing = SchedulerCore("run", 1000, LinearSchedule(1000), per_iteration=True)
    guessing.load_state_dict(saved)
    guessing.on_report(report(560, iteration=2, policy_version=2))
    assert guessing.p_partial() == pytest.approx(0.56)  # what minor 4 and older learners get
