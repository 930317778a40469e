"""The scheduler's state file: JSON, written to a temporary file and renamed over the old one."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from pogrl.scheduler.core import SchedulerCore
from pogrl.scheduler.schedules import ConstantSchedule

SCHEDULER_STATE_FILE = "scheduler_state.json"
WAY_OUT = "delete it to take the counter from the learner's checkpoint"


class SchedulerStateError(ValueError):
    """A state file that cannot be resumed from; the message is one line: the path, the cause, the way out."""

    def __init__(self, path: Path, cause: str) -> None:
        super().__init__(f"{path} is not a scheduler state file this run can resume from ({cause}); {WAY_OUT}")


def save_state(path: Path, state: dict[str, Any]) -> None:
    """Atomic: a reader (or a restarted scheduler) sees the old file or the new one, never a torn one."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(state, sort_keys=True) + "\n")
    os.replace(tmp, path)


def load_state(path: Path) -> dict[str, Any] | None:
    """The saved state, or None when there is no file; SchedulerStateError (a ValueError) when it is not
    a state file."""
    try:
        text = path.read_text()
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as error:
        raise SchedulerStateError(path, f"cannot read it: {error}") from error
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise SchedulerStateError(path, f"not JSON: {error}") from error
    if not isinstance(data, dict):
        raise SchedulerStateError(path, f"it holds a JSON {type(data).__name__}, not an object")
    return data


def check_state(path: Path, run_id: str) -> None:
    """Raise SchedulerStateError unless `path` is absent or a scheduler of run `run_id` can resume from it."""
    state = load_state(path)
    if state is None:
        return
    group = state.get("group_credits", [])
    learners = 1 + len(group) if isinstance(group, list) else 1  # the group it was written by
    try:
        SchedulerCore(run_id, learners, ConstantSchedule(0.0), learners=learners).load_state_dict(state)
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as error:
        raise SchedulerStateError(path, _cause(error)) from error


def _cause(error: Exception) -> str:
    if isinstance(error, KeyError):
        return f"no {error}"
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__
