"""Tasks: environments with a full observation and a model of the partial view.

Importing this package registers every task with gymnasium (see `registration`).
"""

from pogrl.actor.tasks.base import Task
from pogrl.actor.tasks.history_wrapper import HistoryObservation
from pogrl.actor.tasks.registration import ENVIRONMENTS, make_env, register_environments
from pogrl.actor.tasks.registry import make_task, task_ids
from pogrl.actor.tasks.view import ObservationView

register_environments()

__all__ = [
    "ENVIRONMENTS",
    "HistoryObservation",
    "ObservationView",
    "Task",
    "make_env",
    "make_task",
    "register_environments",
    "task_ids",
]
