"""SAC updates per second: pogrl's SAC update against Stable-Baselines3's SAC.train(), same process.

Identical sizes: a Hopper-like layout (11-dim views, 3-dim actions, 4 frames: 60-dim input), policy
and twin Q networks 2x256 ReLU, batch 256, one thread. Each side samples from its own replay buffer
holding the same number of random transitions; SB3's train() samples inside, so pogrl is timed as
sample + update too (update-only and sample-only are printed as well). Rounds alternate between the
two and the best round of each counts; every rate is per CPU-second of this process
(`time.process_time`), which a shared, loaded machine distorts far less than wall time.

The FLOP floor: the matmul FLOPs of one update (counted by `torch.utils.flop_counter` on a real
update: every mm/addmm/bmm/baddbmm forward and backward) at this machine's float32 matmul rate,
measured in the same run on a 256x256x256 product (one thread). Targets: pogrl >= 2x SB3, and
pogrl's update >= 60% of the floor (floor time / update time). Also timed: pogrl with
`matmul_dtype="bfloat16"` (the matmuls under a bfloat16 autocast; SB3 and the headline ratio stay
float32), and the ATen calls of one update as torch.profiler counts them (top level, and with the
calls they make). `--compile` also times the update's losses under torch.compile (slower than
eager on CPU here; see docs/performance.md). Last line: pogrl's rate over SB3's.

    python benchmarks/bench_sac_update.py [--updates 200] [--rounds 3] [--transitions 100000] [--compile]

Needs stable-baselines3 (pip install stable-baselines3; it uses the installed torch).
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from pogrl.learner.replay import ReplayBuffer
from pogrl.learner.sac import SAC, SACConfig
from pogrl.policy.history import HistoryLayout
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


def sb3_model(input_dim: int, transitions: int, device: str = "cpu") -> Any:
    from stable_baselines3 import SAC as SB3SAC
    from stable_baselines3.common.logger import configure

    model = SB3SAC("MlpPolicy", _BoxEnv(input_dim), learning_rate=3e-4, buffer_size=transitions + 1,
                   learning_starts=0, batch_size=BATCH, tau=0.005, gamma=0.99, train_freq=1, gradient_steps=1,
                   policy_kwargs={"net_arch": [256, 256]}, device=device, seed=0, verbose=0)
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
    """Calls per CPU-second."""
    start = time.process_time()
    fn(updates)
    return updates / (time.process_time() - start)


def matmul_gflops(size: int = 256, calls: int = 200, rounds: int = 5) -> float:
    """float32 [size x size] @ [size x size] GFLOP per CPU-second, best round (one thread)."""
    a, b = torch.randn(size, size), torch.randn(size, size)
    for _ in range(10):
        a @ b
    best = 0.0
    for _ in range(rounds):
        start = time.process_time()
        for _ in range(calls):
            a @ b
        best = max(best, 2 * size**3 * calls / (time.process_time() - start) / 1e9)
    return best


def update_flops(fn: Any) -> int:
    """Matmul FLOPs of one call of fn (forward and backward), as torch counts them."""
    from torch.utils.flop_counter import FlopCounterMode

    with FlopCounterMode(display=False) as counter:
        fn(1)
    return int(counter.get_total_flops())


def aten_calls(fn: Any) -> tuple[int, int]:
    """ATen calls of one call of fn, as torch.profiler records them: (top level, all including nested)."""
    from torch.profiler import profile

    with profile() as prof:
        fn(1)
    aten = [e for e in prof.events() if e.name.startswith("aten::")]
    top = [e for e in aten if e.cpu_parent is None or not e.cpu_parent.name.startswith("aten::")]
    return len(top), len(aten)


def compiled_update(sac: SAC) -> Any:
    """The update with its losses under torch.compile (same math as SAC.update; diagnostics left out)."""
    from pogrl.learner.sac.learning import actor_loss, critic_loss, critic_target, polyak_update, temperature_grad

    def losses(batch: Any, noise: torch.Tensor, alpha: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        n = len(batch)
        target = critic_target(sac.policy, sac.critic_target, batch.next_inputs, batch.critic_next_inputs,
                               batch.rewards, batch.terminated, alpha, sac.config.gamma, noise[n:])
        features = sac.critic.features(batch.critic_inputs)
        q = sac.critic.head(features, batch.actions, sac._online)
        pi_actions, pi_log_probs = sac.policy.squashed_sample(batch.inputs, noise[:n])
        q_pi = sac.critic.head(features.detach(), pi_actions, sac._frozen)
        return critic_loss(q, target) + actor_loss(pi_log_probs, q_pi, alpha), pi_log_probs

    compiled = torch.compile(losses, dynamic=False)

    def update(batch: Any) -> None:
        noise = sac.draw_noise(len(batch))
        total, log_probs = compiled(batch, noise, sac.log_alpha.detach().exp())
        sac.optimizer.zero_grad(set_to_none=True)
        total.backward()
        sac.log_alpha.grad = temperature_grad(log_probs, sac.target_entropy)
        sac.optimizer.step()
        polyak_update(sac._target, sac._online, sac.config.tau)

    return update


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--transitions", type=int, default=100_000)
    parser.add_argument("--compile", action="store_true", help="also time the update under torch.compile")
    parser.add_argument("--write-docs", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)

    layout = HistoryLayout(obs_dim=OBS, action_dim=ACT, discrete=False, length=FRAMES)
    buffer = ReplayBuffer(layout, capacity=int(args.transitions * 1.1) + 1000)
    for chunk in random_chunks(args.transitions):
        buffer.add_chunk(chunk)
    sac = SAC(layout, SACConfig(batch_size=BATCH, learning_starts=0, replay_mode="sample"))
    sac16 = SAC(layout, SACConfig(batch_size=BATCH, learning_starts=0, replay_mode="sample", matmul_dtype="bfloat16"))
    rng = np.random.default_rng(0)
    fixed = sac.sample(buffer, rng, 0.5)
    model = sb3_model(layout.input_dim, args.transitions)

    def ours(k: int) -> None:
        for _ in range(k):
            sac.update(sac.sample(buffer, rng, 0.5))

    def ours_bf16(k: int) -> None:
        for _ in range(k):
            sac16.update(sac16.sample(buffer, rng, 0.5))

    def ours_update(k: int) -> None:
        for _ in range(k):
            sac.update(fixed)

    def ours_sample(k: int) -> None:
        for _ in range(k):
            sac.sample(buffer, rng, 0.5)

    def sb3(k: int) -> None:
        model.train(gradient_steps=k, batch_size=BATCH)

    ours(10)
    ours_bf16(10)
    sb3(10)
    flops = update_flops(ours_update)
    sb3_flops = update_flops(sb3)
    top_calls, all_calls = aten_calls(ours_update)
    runs: dict[str, Any] = {"ours": ours, "sb3": sb3, "ours_update": ours_update, "ours_bf16": ours_bf16}
    if args.compile:
        started = time.perf_counter()
        step = compiled_update(sac)
        step(fixed)
        print(f"torch.compile of the losses: {time.perf_counter() - started:.0f} s", flush=True)

        def ours_compiled(k: int) -> None:
            for _ in range(k):
                step(fixed)

        ours_compiled(5)
        runs["ours_compiled"] = ours_compiled
    rates = dict.fromkeys([*runs, "ours_sample", "matmul"], 0.0)
    for _ in range(args.rounds):
        for name, fn in runs.items():
            rates[name] = max(rates[name], best_rate(fn, args.updates))
        rates["ours_sample"] = max(rates["ours_sample"], best_rate(ours_sample, 5 * args.updates))
        rates["matmul"] = max(rates["matmul"], matmul_gflops())
    floor_ms = flops / (rates["matmul"] * 1e9) * 1e3
    update_ms = 1e3 / rates["ours_update"]
    efficiency = floor_ms / update_ms
    print(f"layout: input {layout.input_dim}, actions {ACT}, networks 2x256, batch {BATCH}, 1 thread, "
          f"{len(buffer)} transitions ({buffer.nbytes / buffer.capacity:.0f} bytes per slot); rates per CPU-second")
    print(f"matmul rate (float32 256^3, 1 thread):  {rates['matmul']:.1f} GFLOP/s")
    print(f"FLOPs per update (matmuls, fwd + bwd):  pogrl {flops / 1e6:.0f} MFLOP, SB3 {sb3_flops / 1e6:.0f} MFLOP")
    print(f"FLOP floor:                           {floor_ms:.2f} ms per update ({1e3 / floor_ms:.0f} updates/s)")
    print(f"pogrl replay sample (mode 'sample'):  {1e3 / rates['ours_sample']:.3f} ms per batch")
    print(f"ATen calls per update (profiler):     {top_calls} top level, {all_calls} with nested calls")
    print(f"pogrl update only:                    {rates['ours_update']:.1f} updates/s ({update_ms:.2f} ms; "
          f"{efficiency:.0%} of the floor, target 60%)")
    if "ours_compiled" in rates:
        print(f"pogrl update, torch.compile:          {rates['ours_compiled']:.1f} updates/s")
    print(f"pogrl sample + update:                {rates['ours']:.1f} updates/s")
    print(f"pogrl sample + update, bfloat16:      {rates['ours_bf16']:.1f} updates/s")
    print(f"SB3 SAC.train (sample + update):      {rates['sb3']:.1f} updates/s "
          f"({rates['sb3'] * sb3_flops / 1e9 / rates['matmul']:.0%} of its floor)")
    ratio = rates["ours"] / rates["sb3"]
    ratio_bf16 = rates["ours_bf16"] / rates["sb3"]
    if args.write_docs:
        from perfdoc import record

        record("bench_sac_update", f"`python benchmarks/bench_sac_update.py --updates {args.updates} --rounds "
               f"{args.rounds} --transitions {args.transitions}`",
               f"pogrl sample+update {rates['ours']:.1f}/s vs SB3 SAC.train {rates['sb3']:.1f}/s per CPU-second = "
               f"{ratio:.2f}x (target 2x); update {update_ms:.1f} ms against a floor of {floor_ms:.1f} ms "
               f"({flops / 1e6:.0f} MFLOP at {rates['matmul']:.0f} GFLOP/s) = {efficiency:.0%} (target 60%); "
               f"{top_calls} ATen calls per update ({all_calls} with nested); matmul_dtype=bfloat16: "
               f"{rates['ours_bf16']:.1f}/s = {ratio_bf16:.2f}x")
    print(f"ratio pogrl (bfloat16 matmuls) / SB3: {ratio_bf16:.2f}")
    print(f"ratio pogrl / SB3: {ratio:.2f}")


if __name__ == "__main__":
    main()
