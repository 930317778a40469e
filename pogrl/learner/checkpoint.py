"""Atomic checkpoints of a learner: write to a temporary file, then rename over the old one.

The learner's state goes to CHECKPOINT_FILE; SAC's replay buffer, optionally and on a slower cadence,
to REPLAY_FILE (same format, same atomic write; it is large, so it is written less often). Both are
read with weights_only=True (`load_plain`): a state must hold tensors, containers and primitives only.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch

from pogrl.learner.artifacts import CHECKPOINT_FILE, REPLAY_FILE
from pogrl.policy.files import ArtifactError, load_plain

FORMAT = 1
_REMEDIES = {
    CHECKPOINT_FILE: "start the run afresh in a new run directory",
    REPLAY_FILE: "delete it to resume with an empty replay",
}


def save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    torch.save({"format": FORMAT, **state}, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: Path) -> dict[str, Any]:
    """The state saved by save_checkpoint; ArtifactError (a ValueError, one line) for a missing, unreadable,
    crafted or older file, or one of another format."""
    remedy = _REMEDIES.get(path.name, _REMEDIES[CHECKPOINT_FILE])
    if not path.exists():
        raise ArtifactError(f"no checkpoint at {path}")
    state = load_plain(path, remedy)
    if not isinstance(state, dict):
        raise ArtifactError(f"{path} is not a pogrl checkpoint (it holds a {type(state).__name__}); {remedy}")
    if state.get("format") != FORMAT:
        raise ArtifactError(f"{path} has checkpoint format {state.get('format')}, this version reads {FORMAT}; "
                            f"{remedy}")
    return state
