"""SAC updates per second: pogrl's SAC update against Stable-Baselines3's SAC.train(), same process.

Identical sizes: a Hopper-like layout (11-dim views, 3-dim actions, 4 frames: 60-dim input), policy
and twin Q networks 2x256 ReLU, batch 256, one thread. Each side samples from its own replay buffer
holding the same number of random transitions; SB3's train() samples inside, so pogrl is timed as
sample + update too (update-only and sample-only are printed as well). Rounds alternate between the
two and the best round of each counts, which damps noise from other load on the machine. Last line:
pogrl's rate over SB3's.

    python benchmarks/bench_sac_update.py [--updates 200] [--rounds 3] [--transitions 100000]

Needs stable-baselines3 (pip install stable-baselines3; it uses the installed torch).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from pogrl.actor.history import HistoryLayout
from pogrl.learner.replay import ReplayBuffer
from pogrl.learner.sac import SAC, SACConfig
from pogrl.proto import PROTOCOL_MAJOR, NDArray, TrajectoryChunk

OBS, ACT, FRAMES, BATCH = 11, 3, 4, 256


def random_chunks(transitions: int, rows: int = 64, episode: int = 1000) -> list[TrajectoryChunk]:
    """Chunks as the actor sends them: `rows` new rows, FRAMES context rows after an episode's first chunk."""
    rng = np.random.default_rng(0)
    chunks, step, episode_id = [], 0, 0
    while sum(c.n_new for c in chunks) < transitions:
        ctx = min(FRAMES, step)
        n = min(rows, episode - step)
        total = ctx + n
        end = step + n == episode
        flags = np.zeros(total, bool)
        flags[-1] = end
        full = rng.normal(size=(total + 1, OBS)).astype(np.float32)
        partial = full.copy()
        partial[:, 2:7] = 0.0
        chunks.append(TrajectoryChunk(
            v=PROTOCOL_MAJOR, run_id="bench", actor_id="a", env_index=0, episode_id=episode_id, seq=len(chunks),
            policy_version=0, first_step=step, n_context=ctx,
            full_obs=NDArray.from_numpy(full), partial_obs=NDArray.from_numpy(partial),
            acted_partial=NDArray.from_numpy(rng.random(total + 1) < 0.5),
            actions=NDArray.from_numpy(rng.uniform(-1, 1, (total, ACT)).astype(np.float32)),
            log_probs=NDArray.from_numpy(np.zeros(total, np.float32)),
            rewards=NDArray.from_numpy(rng.normal(size=total).astype(np.float32)),
            terminated=NDArray.from_numpy(flags), truncated=NDArray.from_numpy(np.zeros(total, bool)),
        ))
        step += n
        if end:
            step, episode_id = 0, episode_id + 1
    return chunks


class _BoxEnv(gym.Env[np.ndarray, np.ndarray]):
    """Only the spaces SB3 needs to build its networks and buffer."""

    def __init__(self, obs_dim: int) -> None:
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (ACT,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        return np.zeros(self.observation_space.shape, np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        return np.zeros(self.observation_space.shape, np.float32), 0.0, False, False, {}


def sb3_model(input_dim: int, transitions: int) -> Any:
    from stable_baselines3 import SAC as SB3SAC
    from stable_baselines3.common.logger import configure

    model = SB3SAC("MlpPolicy", _BoxEnv(input_dim), learning_rate=3e-4, buffer_size=transitions + 1,
                   learning_starts=0, batch_size=BATCH, tau=0.005, gamma=0.99, train_freq=1, gradient_steps=1,
                   policy_kwargs={"net_arch": [256, 256]}, device="cpu", seed=0, verbose=0)
    model.set_logger(configure(folder=None, format_strings=[]))
    model._current_progress_remaining = 1.0
    rng = np.random.default_rng(0)
    buffer = model.replay_buffer
    n = transitions  # fill the arrays directly: what add() would leave, without a Python loop
    buffer.observations[:n, 0] = rng.normal(size=(n, input_dim))
    buffer.next_observations[:n, 0] = rng.normal(size=(n, input_dim))
    buffer.actions[:n, 0] = rng.uniform(-1, 1, (n, ACT))
    buffer.rewards[:n, 0] = rng.normal(size=n)
    buffer.dones[:n, 0] = rng.random(n) < 0.001
    buffer.pos, buffer.full = n, False
    return model


def best_rate(fn: Any, updates: int) -> float:
    start = time.perf_counter()
    fn(updates)
    return updates / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--transitions", type=int, default=100_000)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)

    layout = HistoryLayout(obs_dim=OBS, action_dim=ACT, discrete=False, length=FRAMES)
    buffer = ReplayBuffer(layout, capacity=int(args.transitions * 1.1) + 1000)
    for chunk in random_chunks(args.transitions):
        buffer.add_chunk(chunk)
    sac = SAC(layout, SACConfig(batch_size=BATCH, learning_starts=0, replay_mode="sample"))
    rng = np.random.default_rng(0)
    fixed = sac.sample(buffer, rng, 0.5)
    model = sb3_model(layout.input_dim, args.transitions)

    def ours(k: int) -> None:
        for _ in range(k):
            sac.update(sac.sample(buffer, rng, 0.5))

    def ours_update(k: int) -> None:
        for _ in range(k):
            sac.update(fixed)

    def ours_sample(k: int) -> None:
        for _ in range(k):
            sac.sample(buffer, rng, 0.5)

    def sb3(k: int) -> None:
        model.train(gradient_steps=k, batch_size=BATCH)

    ours(10)
    sb3(10)
    rates: dict[str, float] = {"ours": 0.0, "ours_update": 0.0, "ours_sample": 0.0, "sb3": 0.0}
    for _ in range(args.rounds):
        rates["ours"] = max(rates["ours"], best_rate(ours, args.updates))
        rates["sb3"] = max(rates["sb3"], best_rate(sb3, args.updates))
        rates["ours_update"] = max(rates["ours_update"], best_rate(ours_update, args.updates))
        rates["ours_sample"] = max(rates["ours_sample"], best_rate(ours_sample, 5 * args.updates))
    print(f"layout: input {layout.input_dim}, actions {ACT}, networks 2x256, batch {BATCH}, 1 thread, "
          f"{len(buffer)} transitions ({buffer.nbytes / buffer.capacity:.0f} bytes per slot)")
    print(f"pogrl replay sample (mode 'sample'):  {1e3 / rates['ours_sample']:.3f} ms per batch")
    print(f"pogrl update only:                    {rates['ours_update']:.1f} updates/s")
    print(f"pogrl sample + update:                {rates['ours']:.1f} updates/s")
    print(f"SB3 SAC.train (sample + update):      {rates['sb3']:.1f} updates/s")
    print(f"ratio pogrl / SB3: {rates['ours'] / rates['sb3']:.2f}")


if __name__ == "__main__":
    main()
