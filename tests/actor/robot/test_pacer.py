"""The fixed control rate: sleeps to each deadline, counts the missed ones, never bursts to catch up."""

from __future__ import annotations

import pytest

from pogrl.actor.robot.pacer import Pacer


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0
        self.sleeps: list[float] = []

    def now(self) -> float:
        return self.t

    def sleep_until(self, deadline: float) -> None:
        self.sleeps.append(deadline)
        self.t = max(self.t, deadline)


def test_periods_on_time_sleep_to_each_deadline() -> None:
    clock = FakeClock()
    pacer = Pacer(50.0, clock)
    for _ in range(4):
        clock.t += 0.005  # 5 ms of work in a 20 ms period
        assert pacer.tick()
    assert clock.sleeps == pytest.approx([0.02, 0.04, 0.06, 0.08])
    timing = pacer.timing
    assert (timing.periods, timing.missed) == (4, 0)
    assert timing.busy_s == pytest.approx(0.02)
    assert timing.counters(pacer.period_s)["robot/load"] == pytest.approx(0.25)


def test_a_late_period_counts_as_missed_and_the_next_starts_at_once() -> None:
    clock = FakeClock()
    pacer = Pacer(100.0, clock)  # 10 ms
    clock.t += 0.004
    assert pacer.tick()
    clock.t += 0.025  # from 10 ms to 35 ms: past the deadline at 20 ms by 15 ms
    assert not pacer.tick()
    late = clock.t
    clock.t += 0.002
    assert pacer.tick()
    assert clock.sleeps[-1] == pytest.approx(late + 0.01)  # the schedule restarted from the late tick
    timing = pacer.timing
    assert (timing.periods, timing.missed) == (3, 1)
    assert timing.worst_overrun_s == pytest.approx(0.015)
    assert timing.counters(pacer.period_s)["robot/missed_deadlines"] == 1.0


def test_restart_excludes_pauses_and_resets_from_the_timing() -> None:
    clock = FakeClock()
    pacer = Pacer(100.0, clock)
    clock.t += 5.0  # a long reset of the robot
    pacer.restart()
    clock.t += 0.003
    assert pacer.tick()
    assert pacer.timing.missed == 0
    assert pacer.timing.busy_s == pytest.approx(0.003)


def test_the_rate_must_be_positive() -> None:
    with pytest.raises(ValueError, match="positive"):
        Pacer(0.0)
