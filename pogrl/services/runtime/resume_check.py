"""What `pogrl train --resume` checks before it starts anything: that the learner can load its
checkpoint, that a new budget is more than the run already has, that the scheduler can load its state
file, and that SAC's saved replay is readable. Each problem is a ValueError of one line that names the
file and the way out."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from pogrl.actor.core import task_layout
from pogrl.learner.checkpoint import CHECKPOINT_FILE, REPLAY_FILE, load_checkpoint
from pogrl.policy.files import ArtifactError
from pogrl.scheduler.persistence import SCHEDULER_STATE_FILE, check_state
from pogrl.scheduler.schedules import schedule_from_dict
from pogrl.services.config.settings import RunConfig
from pogrl.services.roles.learner_service import build_core

_LOAD_ERRORS = (KeyError, TypeError, ValueError, RuntimeError, IndexError, AttributeError)


def check_resume(run_dir: Path, config: RunConfig, steps: int | None) -> None:
    """Raise ValueError (one line) unless `run_dir` can go on under `config` to a budget of `steps` (None: as
    configured)."""
    path = run_dir / CHECKPOINT_FILE
    state = load_checkpoint(path)
    samples = checkpoint_samples(path, state)
    if steps is not None and steps <= samples:
        raise ValueError(f"--steps {steps}: the run in {run_dir} already has {samples} samples (its {CHECKPOINT_FILE});"
                         f" ask for more than {samples}")
    check_learner_state(path, config, state)
    check_state(run_dir / SCHEDULER_STATE_FILE, config.run_id)
    replay = run_dir / REPLAY_FILE
    if config.off_policy and config.replay_checkpoint_every and replay.exists():
        load_checkpoint(replay)


def checkpoint_samples(path: Path, state: dict[str, Any]) -> int:
    """The samples a checkpoint's learner had accepted."""
    counters = state.get("counters")
    samples = counters.get("accepted_samples") if isinstance(counters, dict) else None
    if not isinstance(samples, int) or samples < 0:
        raise ArtifactError(f"{path} is not a pogrl learner checkpoint (no counters.accepted_samples)")
    return samples


def check_learner_state(path: Path, config: RunConfig, state: dict[str, Any]) -> None:
    """Load `state` into a learner built from `config`, as the resumed learner will (its global RNG untouched)."""
    task = config.make_task()
    try:
        with torch.random.fork_rng(devices=[]):
            build_core(config, "learner", task_layout(task, config.policy_history_length), task).load_state_dict(state)
        schedules = state.get("schedule", {})
        for saved in (schedules["current"], schedules["pending"]) if schedules else ():
            if saved is not None:
                schedule_from_dict(saved)
    except _LOAD_ERRORS as error:
        raise ArtifactError(f"{path} does not fit the run's config.yaml ({_cause(error)}); start the run afresh "
                            "in a new run directory, or restore the config it was written with") from error


def _cause(error: Exception) -> str:
    if isinstance(error, KeyError):
        return f"no {error}"
    text = " ".join(str(error).split())  # torch's load errors run to many lines
    return text[:240] if text else type(error).__name__
