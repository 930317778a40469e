"""What a robot side is: the task options that differ from the simulation, and how it is driven."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError


class RobotConfig(BaseModel):
    """Read from YAML by `pogrl robot --robot FILE` and `pogrl eval --robot FILE`."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    actor_id: str = Field("robot-0", pattern=r"^[A-Za-z0-9_.\-]{1,64}$")  # the robot actor's id on the bus
    task_options: dict[str, Any] = {}  # options of the run's task that differ on the robot (its dynamics)
    control_hz: float = Field(50.0, gt=0)  # the fixed control rate (one action per period)
    separate_process: bool = True  # run the simulated robot in a process of its own
    full_observation: bool = True  # the robot also measures the full state (a real one may measure less)
    seed: int = Field(0, ge=0)  # seeds episode resets and action sampling


def load_robot_config(path: Path | None) -> RobotConfig:
    """The config in a YAML file (None: the defaults); ValueError names a bad field."""
    if path is None:
        return RobotConfig()
    data = yaml.safe_load(path.read_text()) or {}
    try:
        return RobotConfig.model_validate(data)
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "(top level)"
        raise ValueError(f"{path}: {where}: {first['msg']}") from None
