"""Mixing schedules: the probability that a sample is partial, as a function of run progress.

Progress is counted in samples accepted by the learner (the global counter). With fixed-size
batches this equals the paper's iterations times the batch size.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import msgspec

from pogrl.proto import ProtocolError, ScheduleSpec

ObsSetting = Literal["full", "partial", "guided"]
ScheduleKind = Literal["linear", "cosine", "step", "exponential", "table"]


class Schedule(Protocol):
    def p_partial(self, samples: int) -> float: ...


def _progress(samples: int, n_mix: int) -> float:
    return min(1.0, max(0.0, samples / n_mix))


@dataclass(frozen=True)
class _Ramp:
    n_mix: int  # samples over which p_partial goes from 0 to 1 (the paper: half of the run)

    def __post_init__(self) -> None:
        if self.n_mix < 1:
            raise ValueError(f"n_mix must be at least 1, got {self.n_mix}")


@dataclass(frozen=True)
class LinearSchedule(_Ramp):
    """The paper's: p rises linearly from 0 to 1 over the first n_mix samples, then stays 1."""

    def p_partial(self, samples: int) -> float:
        return _progress(samples, self.n_mix)


@dataclass(frozen=True)
class CosineSchedule(_Ramp):
    """p = (1 - cos(pi x)) / 2: slow at both ends of the mixing phase."""

    def p_partial(self, samples: int) -> float:
        return (1.0 - math.cos(math.pi * _progress(samples, self.n_mix))) / 2.0


@dataclass(frozen=True)
class StepSchedule(_Ramp):
    """p climbs in `levels` equal stairs: 0, 1/levels, ..., reaching 1 at n_mix."""

    levels: int = 4

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.levels < 1:
            raise ValueError(f"levels must be at least 1, got {self.levels}")

    def p_partial(self, samples: int) -> float:
        return math.floor(_progress(samples, self.n_mix) * self.levels) / self.levels


@dataclass(frozen=True)
class ExponentialSchedule(_Ramp):
    """p = (exp(k x) - 1) / (exp(k) - 1): stays full-heavy for longer when k > 0."""

    rate: float = 5.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.rate == 0:
            raise ValueError("rate must be non-zero (rate 0 is the linear schedule)")

    def p_partial(self, samples: int) -> float:
        x = _progress(samples, self.n_mix)
        return math.expm1(self.rate * x) / math.expm1(self.rate)


@dataclass(frozen=True)
class TableSchedule:
    """A user's table of (samples, p) points, linear in between, constant outside."""

    points: tuple[tuple[int, float], ...]

    def __post_init__(self) -> None:
        if not self.points:
            raise ValueError("a schedule table needs at least one (samples, p) point")
        xs = [x for x, _ in self.points]
        if xs != sorted(xs) or len(set(xs)) != len(xs):
            raise ValueError("schedule table sample counts must be strictly increasing")
        if any(not 0.0 <= p <= 1.0 for _, p in self.points):
            raise ValueError("schedule table probabilities must lie in [0, 1]")

    def p_partial(self, samples: int) -> float:
        points = self.points
        if samples <= points[0][0]:
            return points[0][1]
        for (x0, p0), (x1, p1) in itertools.pairwise(points):
            if samples <= x1:
                return p0 + (p1 - p0) * (samples - x0) / (x1 - x0)
        return points[-1][1]


@dataclass(frozen=True)
class ConstantSchedule:
    """`full` is p_partial = 0 throughout, `partial` is 1 throughout."""

    value: float

    def p_partial(self, samples: int) -> float:
        return self.value


def default_n_mix(target_samples: int) -> int:
    """The paper's N_MIX when none is given: half of the budget (at least one sample)."""
    return max(1, target_samples // 2)


def make_schedule(
    obs: ObsSetting,
    target_samples: int,
    n_mix: int | None = None,
    kind: ScheduleKind = "linear",
    levels: int = 4,
    rate: float = 5.0,
    table: Sequence[tuple[int, float]] = (),
) -> Schedule:
    """The schedule for an `--obs` setting; guided defaults to n_mix = half of the budget."""
    if obs == "full":
        return ConstantSchedule(0.0)
    if obs == "partial":
        return ConstantSchedule(1.0)
    if kind == "table":
        return TableSchedule(tuple((int(x), float(p)) for x, p in table))
    mix = n_mix if n_mix is not None else default_n_mix(target_samples)
    if kind == "cosine":
        return CosineSchedule(mix)
    if kind == "step":
        return StepSchedule(mix, levels)
    if kind == "exponential":
        return ExponentialSchedule(mix, rate)
    return LinearSchedule(mix)


_SCHEDULE_TYPES: dict[str, type] = {cls.__name__: cls for cls in (
    LinearSchedule, CosineSchedule, StepSchedule, ExponentialSchedule, TableSchedule, ConstantSchedule)}


def schedule_to_dict(schedule: Schedule) -> dict[str, Any]:
    """A JSON-ready description of one of the schedules above (what the scheduler's state file holds)."""
    name = type(schedule).__name__
    if _SCHEDULE_TYPES.get(name) is not type(schedule):
        raise ValueError(f"{name} is not a schedule this module can save")
    fields = dataclasses.asdict(schedule)  # type: ignore[call-overload]
    if isinstance(schedule, TableSchedule):
        fields["points"] = [list(point) for point in schedule.points]
    return {"kind": name, **fields}


def schedule_from_dict(data: dict[str, Any]) -> Schedule:
    """The schedule `schedule_to_dict` described; ValueError for anything else."""
    fields = dict(data)
    cls = _SCHEDULE_TYPES.get(str(fields.pop("kind", "")))
    if cls is None:
        raise ValueError(f"unknown schedule {data.get('kind')!r}")
    if cls is TableSchedule:
        fields["points"] = tuple((int(x), float(p)) for x, p in fields.get("points", ()))
    try:
        schedule: Schedule = cls(**fields)
    except TypeError as error:
        raise ValueError(f"schedule {data}: {error}") from error
    return schedule


def schedule_spec(schedule: Schedule, from_iteration: int = 0) -> ScheduleSpec:
    """The wire form of one of the schedules above (MixingState.schedule), applying from learner iteration
    `from_iteration`; ValueError for one the protocol's bounds refuse (no peer could decode it)."""
    fields = schedule_to_dict(schedule)
    try:
        return msgspec.convert({**fields, "from_iteration": from_iteration}, ScheduleSpec)
    except (msgspec.ValidationError, ProtocolError) as error:
        raise ValueError(f"{schedule} cannot be broadcast: {error}") from error


def schedule_from_spec(spec: ScheduleSpec) -> Schedule:
    """The schedule a decoded ScheduleSpec describes; ValueError for one these classes refuse."""
    fields = {name: getattr(spec, name) for name in ("n_mix", "levels", "rate", "points", "value")
              if getattr(spec, name) is not None}
    return schedule_from_dict({"kind": spec.kind, **fields})
