"""SAC end to end: the real actor core and acting policy feed the replay buffer; Pendulum-v1."""

from __future__ import annotations

from typing import Literal

import numpy as np
import pytest
import torch

from pogrl.actor.core import ActorCore, ActorSettings
from pogrl.actor.tasks import make_task
from pogrl.learner.replay import ReplayBuffer
from pogrl.learner.sac import DIAGNOSTICS, SAC, SACConfig
from pogrl.policy.acting import ActingPolicy
from pogrl.policy.networks import tensors_from_module
from pogrl.proto import PROTOCOL_MAJOR, Decoder, PolicyWeights, TrajectoryChunk, encode


def publish(sac: SAC, version: int) -> ActingPolicy:
    """The weights as an actor receives them: encoded, decoded, rebuilt from the spec."""
    weights = PolicyWeights(v=PROTOCOL_MAJOR, run_id="run", version=version, iteration=sac.num_updates,
                            spec=sac.spec, tensors=tensors_from_module(sac.policy))
    return ActingPolicy(Decoder(PolicyWeights).decode(encode(weights)), seed=version)


def train(
    steps: int, config: SACConfig, publish_every: int | None, history: int = 1, seed: int = 0
) -> tuple[SAC, ReplayBuffer, list[float], list[TrajectoryChunk], list[dict[str, float]]]:
    torch.manual_seed(seed)
    settings = ActorSettings("run", "actor-0", num_envs=1, history_length=history, chunk_rows=32, seed=seed)
    actor = ActorCore(make_task("gym:Pendulum-v1"), settings)
    space = actor.action_space
    sac = SAC(actor.layout, config, space.low, space.high, seed=seed)
    buffer = ReplayBuffer(actor.layout, config.buffer_size)
    rng = np.random.default_rng(seed)
    version = 0
    acting = publish(sac, version)
    if publish_every is None:
        acting.net = sac.policy  # serial SAC: the actor always runs the newest weights
    returns: list[float] = []
    chunks: list[TrajectoryChunk] = []
    diagnostics: list[dict[str, float]] = []
    episode = 0.0
    for step in range(steps):
        for chunk in actor.step(acting, p_partial=0.0):
            buffer.add_chunk(chunk)
            chunks.append(chunk)
            episode += float(chunk.rewards.to_numpy()[chunk.n_context :].sum())
            if chunk.terminated.to_numpy()[-1] or chunk.truncated.to_numpy()[-1]:
                returns.append(episode)
                episode = 0.0
        for _ in range(sac.updates_due(actor.env_steps)):
            diagnostics.append(sac.update(sac.sample(buffer, rng, p_partial=0.0)))
        if publish_every is not None and (step + 1) % publish_every == 0:
            version += 1
            acting = publish(sac, version)
    for chunk in actor.flush():  # the rows still pending in the adder
        buffer.add_chunk(chunk)
        chunks.append(chunk)
    actor.close()
    return sac, buffer, returns, chunks, diagnostics


def test_smoke_actor_to_replay_to_update_and_back() -> None:
    config = SACConfig(hidden=(32, 32), batch_size=32, learning_starts=150, buffer_size=2000)
    sac, buffer, returns, chunks, diagnostics = train(300, config, publish_every=40, history=2)
    assert buffer.added == len(buffer) == 300
    assert sac.num_updates == len(diagnostics) == 150
    assert any(chunk.n_context > 0 for chunk in chunks)  # version changes cut episodes mid-way
    assert {chunk.policy_version for chunk in chunks} == set(range(8))
    for name in DIAGNOSTICS:
        assert all(np.isfinite(d[name]) for d in diagnostics)
    actions = np.concatenate([c.actions.to_numpy()[c.n_context :] for c in chunks])
    assert np.abs(actions).max() <= 2.0  # squashed onto Pendulum's torque bounds by the network itself
    assert np.abs(actions).max() > 1.0  # and not onto [-1, 1]
    assert len(returns) == 1


@pytest.mark.slow
@pytest.mark.parametrize("matmul_dtype", ["float32", "bfloat16"])
def test_sac_learns_pendulum(matmul_dtype: Literal["float32", "bfloat16"]) -> None:
    """The paper's sizes (2x256, batch 256); about 2 minutes on one CPU thread (bfloat16: about 1)."""
    config = SACConfig(learning_starts=1000, buffer_size=100_000, matmul_dtype=matmul_dtype)
    _, _, returns, _, _ = train(8000, config, publish_every=None)
    assert len(returns) == 40
    assert np.mean(returns[:5]) < -900  # random actions: about -1200
    assert np.mean(returns[-5:]) > -600, returns
