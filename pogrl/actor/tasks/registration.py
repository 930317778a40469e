"""Every task as a registered gymnasium environment (`gymnasium.make("pogrl/Hopper-POMDP-v0")`).

Keyword arguments: `view` ("partial", the default, or "full"), `history_length` (wrap in
`HistoryObservation` with that many frames), `mask` and `observation` as in `make_task`, and the
task's own options (`block_high=0.75`, `max_steps=50`, `reading="prose"`, ...).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from pogrl.actor.tasks.history_wrapper import HistoryObservation
from pogrl.actor.tasks.registry import make_task
from pogrl.actor.tasks.view import ObservationView, View

NAMESPACE = "pogrl"
ENVIRONMENTS: dict[str, str] = {
    f"{NAMESPACE}/RockSample-4-4-v0": "rocksample-4-4",
    f"{NAMESPACE}/RockSample-5-7-v0": "rocksample-5-7",
    f"{NAMESPACE}/RockSample-7-8-v0": "rocksample-7-8",
    f"{NAMESPACE}/LunarLander-POMDP-v0": "lunarlander-pomdp",
    f"{NAMESPACE}/Noisy-LunarLander-v0": "noisy-lunarlander",
    f"{NAMESPACE}/HalfCheetah-POMDP-v0": "halfcheetah",
    f"{NAMESPACE}/Hopper-POMDP-v0": "hopper",
    f"{NAMESPACE}/InvertedDoublePendulum-POMDP-v0": "inverted-double-pendulum",
    f"{NAMESPACE}/Reacher-POMDP-v0": "reacher",
    f"{NAMESPACE}/Swimmer-POMDP-v0": "swimmer",
    f"{NAMESPACE}/Walker2d-POMDP-v0": "walker2d",
    f"{NAMESPACE}/BallInCup-v0": "ball-in-cup",
}


def make_env(task_id: str, view: View = "partial", history_length: int | None = None, **options: Any) -> gym.Env:
    """The task's environment showing one view, optionally as a history (the entry point)."""
    task = make_task(task_id, **options)
    env: gym.Env = ObservationView(task.make_env(), task.make_observation_model(), view)
    if history_length is not None:
        env = HistoryObservation(env, history_length)
    return env


def register_environments() -> None:
    """Register every id in ENVIRONMENTS; ids already registered are left alone."""
    for env_id, task_id in ENVIRONMENTS.items():
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=f"{__name__}:make_env", kwargs={"task_id": task_id})
