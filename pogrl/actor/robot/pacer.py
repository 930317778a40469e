"""Pacer: a fixed control rate on a clock, and the record of the deadlines it missed."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Protocol


class Clock(Protocol):
    def now(self) -> float: ...

    def sleep_until(self, deadline: float) -> None: ...


class MonotonicClock:
    def now(self) -> float:
        return time.monotonic()

    def sleep_until(self, deadline: float) -> None:
        delay = deadline - time.monotonic()
        if delay > 0:
            time.sleep(delay)  # the control period's remainder: pacing a robot, not waiting on an event


@dataclass
class Timing:
    """Control-loop statistics since the start."""

    periods: int = 0  # control periods completed
    missed: int = 0  # periods whose work ran past the deadline
    worst_overrun_s: float = 0.0  # the longest overrun of a deadline
    busy_s: float = 0.0  # time spent working (inference, the robot's step, publishing) over all periods

    def counters(self, period_s: float) -> dict[str, float]:
        mean = self.busy_s / self.periods if self.periods else 0.0
        return {"robot/periods": float(self.periods), "robot/missed_deadlines": float(self.missed),
                "robot/worst_overrun_ms": 1e3 * self.worst_overrun_s, "robot/mean_step_ms": 1e3 * mean,
                "robot/load": mean / period_s}


class Pacer:
    """Work, then `tick()`: waits for the end of the period. A period whose work ran past its deadline
    counts as missed, and the next period starts at once (no burst of catch-up steps)."""

    def __init__(self, hz: float, clock: Clock | None = None) -> None:
        if not hz > 0:
            raise ValueError(f"the control rate must be positive, got {hz}")
        self.period_s = 1.0 / hz
        self.clock = clock or MonotonicClock()
        self.timing = Timing()
        self._start = self.clock.now()
        self._deadline = self._start + self.period_s

    def restart(self) -> None:
        """A new period starts now (after a pause or an episode reset, which are not paced)."""
        self._start = self.clock.now()
        self._deadline = self._start + self.period_s

    def tick(self) -> bool:
        """End the current period; False if its deadline was missed."""
        now = self.clock.now()
        timing = self.timing
        timing.periods += 1
        timing.busy_s += now - self._start
        if now > self._deadline:
            timing.missed += 1
            timing.worst_overrun_s = max(timing.worst_overrun_s, now - self._deadline)
            self.restart()
            return False
        self.clock.sleep_until(self._deadline)
        self._start = self._deadline
        self._deadline += self.period_s
        return True
