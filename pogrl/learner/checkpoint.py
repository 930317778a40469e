"""Atomic checkpoints of a learner: write to a temporary file, then rename over the old one.

The learner's state goes to CHECKPOINT_FILE; SAC's replay buffer, optionally and on a slower cadence,
to REPLAY_FILE (same format, same atomic write; it is large, so it is written less often).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch

CHECKPOINT_FILE = "checkpoint.pt"
REPLAY_FILE = "replay.pt"
FORMAT = 1


def save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    torch.save({"format": FORMAT, **state}, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: Path) -> dict[str, Any]:
    """The state saved by save_checkpoint; a missing file or another format raises ValueError."""
    if not path.exists():
        raise ValueError(f"no checkpoint at {path}")
    state: dict[str, Any] = torch.load(path, weights_only=False)
    if state.get("format") != FORMAT:
        raise ValueError(f"{path} has checkpoint format {state.get('format')}, this version reads {FORMAT}")
    return state
