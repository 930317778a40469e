"""The SAC config validates replay modes against the buffer's own list, kept in a torch-free module."""

from __future__ import annotations

from typing import get_args

import pytest

from pogrl.learner import replay, replay_modes
from pogrl.learner.sac.config import SACConfig


def test_the_config_and_the_buffer_know_the_same_modes() -> None:
    assert replay.REPLAY_MODES == replay_modes.REPLAY_MODES == get_args(replay_modes.ReplayMode)
    assert get_args(replay.ReplayMode) == get_args(replay_modes.ReplayMode)


def test_the_config_refuses_an_unknown_mode() -> None:
    with pytest.raises(ValueError, match="replay_mode"):
        SACConfig(replay_mode="sideways")  # type: ignore[arg-type]
