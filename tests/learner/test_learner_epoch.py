"""The learner's incarnation (epoch): 0 for a fresh run, one more each time it starts from a checkpoint,
stored in the checkpoint as a plain int and published with the weights."""

from __future__ import annotations

from pathlib import Path

from pogrl.actor.core import task_layout
from pogrl.learner.checkpoint import load_checkpoint, save_checkpoint
from pogrl.learner.core import LearnerCore
from pogrl.services.config.settings import build_config
from pogrl.services.roles.learner_service import build_core

CONFIG = build_config({"task": "cartpole", "mask": "1,3", "ppo": {"hidden": [8]}})


def fresh_core() -> LearnerCore:
    task = CONFIG.make_task()
    return build_core(CONFIG, "learner", task_layout(task, CONFIG.policy_history_length), task)


def resumed(core: LearnerCore, path: Path) -> LearnerCore:
    """A new core started from `core`'s checkpoint, written and read as the learner does."""
    save_checkpoint(path, core.state_dict())
    successor = fresh_core()
    successor.load_state_dict(load_checkpoint(path))
    return successor


def test_a_fresh_learner_is_epoch_0() -> None:
    core = fresh_core()
    assert core.epoch == 0
    assert core.weights().epoch == 0
    assert core.state_dict()["epoch"] == 0


def test_each_start_from_a_checkpoint_is_the_next_epoch(tmp_path: Path) -> None:
    first = fresh_core()
    first.counters.policy_version = 7
    second = resumed(first, tmp_path / "checkpoint.pt")
    assert (second.epoch, second.weights().epoch, second.weights().version) == (1, 1, 7)
    saved = load_checkpoint(tmp_path / "checkpoint.pt")
    assert type(saved["epoch"]) is int  # a plain int, as weights_only loading wants
    third = resumed(second, tmp_path / "checkpoint.pt")
    assert third.weights().epoch == 2


def test_a_checkpoint_from_before_epochs_resumes_as_epoch_1(tmp_path: Path) -> None:
    state = fresh_core().state_dict()
    del state["epoch"]
    save_checkpoint(tmp_path / "checkpoint.pt", state)
    core = fresh_core()
    core.load_state_dict(load_checkpoint(tmp_path / "checkpoint.pt"))
    assert core.weights().epoch == 1
