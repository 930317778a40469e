"""The scheduler's state file: JSON, written to a temporary file and renamed over the old one."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

SCHEDULER_STATE_FILE = "scheduler_state.json"


def save_state(path: Path, state: dict[str, Any]) -> None:
    """Atomic: a reader (or a restarted scheduler) sees the old file or the new one, never a torn one."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(state, sort_keys=True) + "\n")
    os.replace(tmp, path)


def load_state(path: Path) -> dict[str, Any] | None:
    """The saved state, or None when there is no file; ValueError when it is not a state file."""
    try:
        text = path.read_text()
    except FileNotFoundError:
        return None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise ValueError(f"{path} is not a scheduler state file: {error}") from error
    if not isinstance(data, dict):
        raise ValueError(f"{path} is not a scheduler state file")
    return data
