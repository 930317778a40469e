import itertools
import math

import pytest

from pogrl.scheduler import (
    CosineSchedule,
    ExponentialSchedule,
    LinearSchedule,
    StepSchedule,
    TableSchedule,
    make_schedule,
)


@pytest.mark.parametrize("schedule", [LinearSchedule(100), CosineSchedule(100), StepSchedule(100, 4),
                                      ExponentialSchedule(100, 3.0), ExponentialSchedule(100, -3.0)])
def test_every_ramp_goes_from_0_to_1_monotonically_and_stays(schedule: object) -> None:
    values = [schedule.p_partial(x) for x in range(0, 201)]  # type: ignore[attr-defined]
    assert values[0] == 0.0
    assert values[100] == pytest.approx(1.0)
    assert values[200] == pytest.approx(1.0)
    assert all(b >= a - 1e-12 for a, b in itertools.pairwise(values))


def test_known_values() -> None:
    assert CosineSchedule(100).p_partial(25) == pytest.approx((1 - math.cos(math.pi / 4)) / 2)
    assert StepSchedule(100, 4).p_partial(49) == 0.25
    assert StepSchedule(100, 4).p_partial(50) == 0.5
    assert ExponentialSchedule(100, 2.0).p_partial(50) == pytest.approx(math.expm1(1.0) / math.expm1(2.0))


def test_table_interpolates_and_clamps() -> None:
    table = TableSchedule(((10, 0.2), (20, 0.6), (30, 1.0)))
    assert [table.p_partial(x) for x in (0, 10, 15, 20, 25, 30, 99)] == pytest.approx([0.2, 0.2, 0.4, 0.6, 0.8, 1, 1])


@pytest.mark.parametrize("points", [(), ((10, 0.1), (5, 0.2)), ((0, 1.5),)])
def test_bad_tables_are_refused(points: tuple[tuple[int, float], ...]) -> None:
    with pytest.raises(ValueError, match="table"):
        TableSchedule(points)


def test_make_schedule_kinds() -> None:
    assert isinstance(make_schedule("guided", 1000, kind="cosine"), CosineSchedule)
    assert make_schedule("guided", 1000, kind="step", levels=2).p_partial(250) == 0.5
    assert make_schedule("guided", 1000, kind="table", table=[(0, 0.0), (100, 1.0)]).p_partial(50) == 0.5
    assert make_schedule("full", 10, kind="cosine").p_partial(5) == 0.0


def test_scheduler_takes_a_new_schedule_from_the_next_iteration() -> None:
    from pogrl.proto import PROTOCOL_MAJOR, SampleReport
    from pogrl.scheduler import ConstantSchedule, SchedulerCore

    def report(samples: int, iteration: int) -> SampleReport:
        return SampleReport(v=PROTOCOL_MAJOR, run_id="run", learner_id="l", accepted_samples=samples,
                            iteration=iteration, policy_version=iteration, accepting=True, done=False, episodes=0,
                            return_last40=None, dropped={}, duplicates=0)

    core = SchedulerCore("run", 1000, LinearSchedule(1000))
    core.on_report(report(100, 1))
    core.set_schedule(ConstantSchedule(1.0))
    assert core.p_partial() == pytest.approx(0.1)  # the batch in progress keeps its schedule
    core.on_report(report(150, 1))
    assert core.p_partial() == pytest.approx(0.15)
    assert core.on_report(report(200, 2))
    assert core.p_partial() == 1.0


def test_set_schedule_arguments_are_checked() -> None:
    from pogrl.services.config.settings import build_config

    config = build_config({"obs": "guided", "steps": 1000, "schedule": {"kind": "cosine"}})
    assert isinstance(config.rescheduled({"n_mix": 10}), CosineSchedule)
    assert config.rescheduled({"n_mix": 10}).p_partial(10) == 1.0
    assert isinstance(config.rescheduled({"schedule": "linear", "n_mix": 10}), LinearSchedule)
    assert config.rescheduled({"schedule": "full"}).p_partial(999) == 0.0
    with pytest.raises(ValueError, match="set_schedule"):
        config.rescheduled({"schedule": "sideways"})
