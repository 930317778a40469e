"""The global sample counter and the mixing schedules."""

from pogrl.scheduler.core import SchedulerCore, SchedulerState
from pogrl.scheduler.schedules import (
    ConstantSchedule,
    CosineSchedule,
    ExponentialSchedule,
    LinearSchedule,
    ObsSetting,
    Schedule,
    ScheduleKind,
    StepSchedule,
    TableSchedule,
    default_n_mix,
    make_schedule,
)

__all__ = [
    "ConstantSchedule",
    "CosineSchedule",
    "ExponentialSchedule",
    "LinearSchedule",
    "ObsSetting",
    "Schedule",
    "ScheduleKind",
    "SchedulerCore",
    "SchedulerState",
    "StepSchedule",
    "TableSchedule",
    "default_n_mix",
    "make_schedule",
]
