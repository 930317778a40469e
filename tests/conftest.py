"""Shared test helpers: a free loopback port and episodes cut into chunks by the real adder."""

from __future__ import annotations

import socket
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest

from pogrl.proto import TrajectoryChunk


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@pytest.fixture(scope="session")
def free_port() -> Callable[[], int]:
    return _free_port


@dataclass
class Episode:
    """One whole episode (obs views have steps + 1 rows) and the chunks the adder cut it into."""

    full: np.ndarray
    partial: np.ndarray
    flags: np.ndarray
    actions: np.ndarray
    log_probs: np.ndarray
    rewards: np.ndarray
    chunks: list[TrajectoryChunk]


def build_episode(
    steps: int,
    *,
    end: str = "terminated",  # "terminated", "truncated" or "cut" (flushed while still running)
    context: int = 3,
    max_rows: int = 4,
    obs_dim: int = 3,
    n_actions: int = 2,
    policy_version: int = 0,
    seq: int = 0,
    actor_id: str = "actor-0",
    episode_id: int = 0,
    seed: int = 0,
    rewards: np.ndarray | None = None,
    flags: np.ndarray | None = None,
) -> Episode:
    rng = np.random.default_rng(seed)
    full = rng.normal(size=(steps + 1, obs_dim)).astype(np.float32)
    partial = full.copy()
    partial[:, 0] = 0.0
    flags = rng.random(steps + 1) < 0.5 if flags is None else np.asarray(flags, dtype=bool)
    actions = rng.integers(0, n_actions, steps).astype(np.int64)
    log_probs = rng.uniform(-2.0, -0.1, steps).astype(np.float32)
    rewards = rng.normal(size=steps).astype(np.float32) if rewards is None else np.asarray(rewards, np.float32)
    # imported here so that a bare `pytest` (repo root not on sys.path) still loads this conftest
    from tests.one_env_adder import OneEnvAdder

    adder = OneEnvAdder("run", actor_id, context, max_rows)
    adder.start(episode_id, full[0], partial[0], bool(flags[0]))
    chunks: list[TrajectoryChunk] = []
    for t in range(steps):
        last = t == steps - 1
        chunk = adder.add(
            actions[t], float(log_probs[t]), float(rewards[t]),
            last and end == "terminated", last and end == "truncated",
            full[t + 1], partial[t + 1], bool(flags[t + 1]), policy_version, seq + len(chunks),
        )
        if chunk is not None:
            chunks.append(chunk)
    if end == "cut":
        chunk = adder.flush(policy_version, seq + len(chunks))
        if chunk is not None:
            chunks.append(chunk)
    return Episode(full, partial, flags, actions, log_probs, rewards, chunks)


@pytest.fixture
def make_episode() -> Callable[..., Episode]:
    return build_episode
