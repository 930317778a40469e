"""The global sample counter and the mixing schedules."""

from pogrl.scheduler.core import SchedulerCore, SchedulerState
from pogrl.scheduler.schedules import ConstantSchedule, LinearSchedule, ObsSetting, Schedule, make_schedule

__all__ = [
    "ConstantSchedule",
    "LinearSchedule",
    "ObsSetting",
    "Schedule",
    "SchedulerCore",
    "SchedulerState",
    "make_schedule",
]
