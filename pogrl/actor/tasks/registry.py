"""Task ids accepted by `pogrl train --task`."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from functools import partial
from typing import Any

import gymnasium as gym

from pogrl.actor.observation import Compose, Mask, ObservationModel, ObservationSpec, parse_dims, parse_observation_spec
from pogrl.actor.tasks.ball_in_cup.task import BallInCupOptions, ball_in_cup_task
from pogrl.actor.tasks.base import Task
from pogrl.actor.tasks.lunar import LunarPOMDPOptions, NoisyLunarOptions, lunar_pomdp_task, noisy_lunar_task
from pogrl.actor.tasks.mujoco import MASKED_MUJOCO, MujocoOptions, PendulumOptions, mujoco_task
from pogrl.actor.tasks.options import TaskOptions, read_options
from pogrl.actor.tasks.rocksample.task import RockSampleOptions, rocksample_task

GYM_PREFIX = "gym:"
_ALIASES = {"cartpole": "CartPole-v1"}


@dataclass(frozen=True)
class _Entry:
    options: type[TaskOptions]
    build: Callable[[str, Any], Task]


_TASKS: dict[str, _Entry] = {
    "rocksample-4-4": _Entry(RockSampleOptions, partial(rocksample_task, board=(4, 4))),
    "rocksample-5-7": _Entry(RockSampleOptions, partial(rocksample_task, board=(5, 7))),
    "rocksample-7-8": _Entry(RockSampleOptions, partial(rocksample_task, board=(7, 8))),
    "rocksample": _Entry(RockSampleOptions, rocksample_task),
    "lunarlander-pomdp": _Entry(LunarPOMDPOptions, lunar_pomdp_task),
    "noisy-lunarlander": _Entry(NoisyLunarOptions, noisy_lunar_task),
    "ball-in-cup": _Entry(BallInCupOptions, ball_in_cup_task),
    **{
        name: _Entry(PendulumOptions if name == "inverted-double-pendulum" else MujocoOptions, mujoco_task)
        for name in MASKED_MUJOCO
    },
}


def task_ids() -> tuple[str, ...]:
    return (*_TASKS, *_ALIASES, GYM_PREFIX + "<id>")


def make_task(
    task_id: str,
    mask: str | None = None,
    *,
    observation: ObservationSpec | Sequence[Any] | Mapping[str, Any] | None = None,
    **options: Any,
) -> Task:
    """The task for an id (see `task_ids`).

    `observation` (a spec, or its config list) replaces the task's own partial view; `mask`
    ("1,3", "2-6") zeroes those dims instead, or after `observation` when both are given.
    `options` are the task's own (validated), or for `gym:<id>` keyword arguments of gym.make.
    """
    if task_id in _TASKS:
        entry = _TASKS[task_id]
        task = entry.build(task_id, read_options(entry.options, task_id, options))
    elif task_id in _ALIASES or (task_id.startswith(GYM_PREFIX) and len(task_id) > len(GYM_PREFIX)):
        gym_id = _ALIASES.get(task_id) or task_id[len(GYM_PREFIX) :]
        task = Task(task_id, partial(gym.make, gym_id, **options), partial(Mask, ()))
    else:
        raise ValueError(f"unknown task {task_id!r}; known: {', '.join(task_ids())}")
    model = _observation_model(observation, mask)
    return task if model is None else replace(task, make_observation_model=model)


def _observation_model(
    observation: ObservationSpec | Sequence[Any] | Mapping[str, Any] | None, mask: str | None
) -> Callable[[], ObservationModel] | None:
    masked = partial(Mask, parse_dims(mask)) if mask else None
    if observation is None:
        return masked
    spec = parse_observation_spec(observation)
    if masked is None:
        return spec.build
    return lambda: Compose([spec.build(), masked()])
