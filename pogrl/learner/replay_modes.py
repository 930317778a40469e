"""The replay buffer's view modes (pogrl.learner.replay), without torch, for the SAC config model."""

from typing import Literal

ReplayMode = Literal["insert", "sample", "full", "partial"]
REPLAY_MODES: tuple[str, ...] = ("insert", "sample", "full", "partial")
