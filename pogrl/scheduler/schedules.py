"""Mixing schedules: the probability that a sample is partial, as a function of run progress."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

ObsSetting = Literal["full", "partial", "guided"]


@dataclass(frozen=True)
class LinearSchedule:
    """p_partial rises linearly from 0 to 1 over the first `n_mix` samples, then stays 1."""

    n_mix: int  # samples over which p_partial goes from 0 to 1 (the paper: half of the run)

    def __post_init__(self) -> None:
        if self.n_mix < 1:
            raise ValueError(f"n_mix must be at least 1, got {self.n_mix}")

    def p_partial(self, samples: int) -> float:
        return min(1.0, max(0.0, samples / self.n_mix))


@dataclass(frozen=True)
class ConstantSchedule:
    """`full` is p_partial = 0 throughout, `partial` is 1 throughout."""

    value: float

    def p_partial(self, samples: int) -> float:
        return self.value


Schedule = LinearSchedule | ConstantSchedule


def make_schedule(obs: ObsSetting, target_samples: int, n_mix: int | None = None) -> Schedule:
    """The schedule for an `--obs` setting; guided defaults to n_mix = half of the budget."""
    if obs == "full":
        return ConstantSchedule(0.0)
    if obs == "partial":
        return ConstantSchedule(1.0)
    return LinearSchedule(n_mix if n_mix is not None else max(1, target_samples // 2))
