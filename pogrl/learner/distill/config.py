"""Distillation settings: where the teacher is, what it is, and how the student fits it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

PolicyKind = Literal["categorical", "gaussian", "squashed_gaussian"]


@dataclass(frozen=True)
class TeacherSpec:
    """The teacher's network, read from its run when the config is resolved; config.yaml keeps it, so that actors
    check the teacher's weights against it without reading the teacher's files."""

    kind: PolicyKind
    """categorical, gaussian (PPO, TRPO, COPOS) or squashed_gaussian (SAC)."""
    input_dim: int
    """Its history input: the task's, at the run's history length."""
    action_dim: int
    """Actions (discrete) or action dimensions."""
    hidden: tuple[int, ...]
    """Hidden layer widths."""
    activation: Literal["tanh", "relu"]
    """Hidden-layer nonlinearity."""
    obs_norm: bool = False
    """It standardises its input (its statistics travel with its weights)."""


@dataclass(frozen=True)
class DistillConfig:
    teacher: str | None = None
    """The teacher: a pogrl run directory (or its policy.pt) whose feed-forward policy acts on this task's full
    view (`pogrl train --teacher RUN_DIR`)."""
    teacher_spec: TeacherSpec | None = None
    """Filled in from the teacher's policy.pt when the config is resolved (leave unset)."""
    batch_steps: int = 2048
    """Samples per update (at least; whole chunks are kept)."""
    minibatches: int = 32
    """Minibatches per epoch."""
    epochs: int = 10
    """Passes over the batch per update."""
    lr: float = 1e-3
    """Adam learning rate of the student."""
    hidden: tuple[int, ...] = (64, 64)
    """Hidden layer widths of the student."""
    activation: Literal["tanh", "relu"] = "tanh"
    """Hidden-layer nonlinearity of the student."""
    max_grad_norm: float = 0.5
    """Gradient clipping by global norm."""

    def __post_init__(self) -> None:
        for name in ("minibatches", "epochs", "batch_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be at least 1")
        if self.batch_steps < self.minibatches:
            raise ValueError(f"batch_steps ({self.batch_steps}) must be at least minibatches ({self.minibatches})")
        if self.lr <= 0 or self.max_grad_norm <= 0:
            raise ValueError("lr and max_grad_norm must be positive")
