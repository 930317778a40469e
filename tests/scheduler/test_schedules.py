"""Mixing schedules: known values of the linear ramp and the --obs settings."""

from __future__ import annotations

import pytest

from pogrl.scheduler import ConstantSchedule, LinearSchedule, make_schedule


def test_linear_known_values() -> None:
    schedule = LinearSchedule(n_mix=1000)
    assert schedule.p_partial(0) == 0.0
    assert schedule.p_partial(250) == pytest.approx(0.25)
    assert schedule.p_partial(500) == pytest.approx(0.5)
    assert schedule.p_partial(1000) == 1.0
    assert schedule.p_partial(5000) == 1.0


def test_linear_is_monotone_and_bounded() -> None:
    schedule = LinearSchedule(n_mix=7)
    values = [schedule.p_partial(s) for s in range(20)]
    assert values == sorted(values)
    assert all(0.0 <= v <= 1.0 for v in values)


@pytest.mark.parametrize("n_mix", [0, -5])
def test_invalid_n_mix_is_rejected(n_mix: int) -> None:
    with pytest.raises(ValueError, match="n_mix"):
        LinearSchedule(n_mix)
    with pytest.raises(ValueError, match="n_mix"):
        make_schedule("guided", 100, n_mix)


def test_full_and_partial_are_constant() -> None:
    full, partial = make_schedule("full", 100), make_schedule("partial", 100)
    assert full == ConstantSchedule(0.0)
    assert partial == ConstantSchedule(1.0)
    for samples in (0, 50, 100, 10_000):
        assert full.p_partial(samples) == 0.0
        assert partial.p_partial(samples) == 1.0


def test_guided_defaults_to_half_the_budget() -> None:
    schedule = make_schedule("guided", 100_000)
    assert schedule == LinearSchedule(50_000)
    assert schedule.p_partial(25_000) == pytest.approx(0.5)
    assert schedule.p_partial(50_000) == 1.0


def test_guided_with_explicit_n_mix_and_tiny_budget() -> None:
    assert make_schedule("guided", 100_000, n_mix=10) == LinearSchedule(10)
    assert make_schedule("guided", 1) == LinearSchedule(1)  # half of 1 sample rounds up to 1
