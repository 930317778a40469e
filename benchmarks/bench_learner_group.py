"""Learner-side throughput of a learner group of 1 and 2 ranks (torch.distributed, gloo on 127.0.0.1).

Each rank is a process running the real learner core (`build_core`, the one `pogrl learner` runs, with
its share of the budget and of each batch) and the group's gradient all-reduce; it is fed prebuilt
chunks of its own actor ids as fast as it takes them (no bus: this measures the learner, not Zenoh or
the actors). Timed per rank: seconds inside `ingest` and inside `work` (the updates); the group's rates
are its samples over the slowest rank's ingest seconds, its updates over the slowest rank's update
seconds, and its samples over the wall time of the whole budget. PPO (cartpole) and SAC (Pendulum) at
the sizes below; a shared machine moves these numbers: run it quiet, with a core per rank. Last line:
the ratio of 2 ranks to 1, measured in this run.

    python benchmarks/bench_learner_group.py [--algos ppo,sac] [--updates 8] [--batch 2048] [--sac-updates 400]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import queue
import socket
import time
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from pogrl.proto import PROTOCOL_MAJOR, NDArray, TrajectoryChunk

ROWS = 64  # rows per chunk: one whole episode each
REDUCES = 50  # gradient all-reduces timed after the run
WORLDS = (1, 2)


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def chunk(run_id: str, actor: str, seq: int, version: int, obs_dim: int, action_dim: int | None,
          rng: np.random.Generator) -> Any:
    """One episode of ROWS steps (random observations, the last step terminal) from `actor`."""
    obs = rng.standard_normal((ROWS + 1, obs_dim)).astype(np.float32)
    actions = (rng.integers(0, 2, ROWS) if action_dim is None
               else rng.uniform(-1, 1, (ROWS, action_dim)).astype(np.float32))
    ended = np.zeros(ROWS, bool)
    ended[-1] = True
    return TrajectoryChunk(
        v=PROTOCOL_MAJOR, run_id=run_id, actor_id=actor, env_index=0, episode_id=seq, seq=seq, policy_version=version,
        first_step=0, n_context=0, full_obs=NDArray.from_numpy(obs), partial_obs=NDArray.from_numpy(obs),
        acted_partial=NDArray.from_numpy(np.zeros(ROWS + 1, bool)), actions=NDArray.from_numpy(actions),
        log_probs=NDArray.from_numpy(np.full(ROWS, -0.7, np.float32)),
        rewards=NDArray.from_numpy(rng.standard_normal(ROWS).astype(np.float32)),
        terminated=NDArray.from_numpy(ended), truncated=NDArray.from_numpy(np.zeros(ROWS, bool)))


def config_for(algo: str, world: int, args: argparse.Namespace) -> Any:
    from pogrl.services.config.settings import build_config

    common = {"obs": "full", "learners": world, "actors": world, "envs_per_actor": 1, "chunk_rows": ROWS}
    if algo == "ppo":
        steps = args.updates * args.batch
        return build_config({"ppo": {"batch_steps": args.batch, "minibatches": 4, "epochs": 2}, **common},
                            task="cartpole", algo="ppo", steps=steps)
    steps = 256 + 2 * ROWS * -(-args.sac_updates // (2 * ROWS))  # whole chunks for every rank of either group
    sac = {"batch_size": 256, "learning_starts": 256, "hidden": [64, 64], "iteration_updates": 10**6}
    return build_config({"sac": sac, **common}, task="gym:Pendulum-v1", algo="sac", steps=steps)


def rank_main(algo: str, rank: int, world: int, port: int, args: argparse.Namespace, out: Any) -> None:
    import torch

    from pogrl.actor.core import task_layout
    from pogrl.learner.group import GroupSpec, LearnerGroup
    from pogrl.proto.assignment import learner_id
    from pogrl.scheduler import ConstantSchedule
    from pogrl.services.roles.learner_service import build_core

    torch.set_num_threads(1)
    config = config_for(algo, world, args)
    task = config.make_task()
    layout = task_layout(task, config.policy_history_length)
    torch.manual_seed(0)
    core: Any = build_core(config, learner_id(rank), layout, task, world)
    group = LearnerGroup(GroupSpec(rank=rank, world=world, port=port))
    try:
        if world > 1:
            core.algorithm.grad_hook = group.average_gradients
            group.broadcast_state(core.algorithm)
        rng = np.random.default_rng(rank)
        action_dim = None if layout.discrete else layout.action_dim
        schedule, ingest_s, work_s = ConstantSchedule(0.0), 0.0, 0.0
        group.barrier()
        started = time.perf_counter()
        for seq in range(-(-core.target_samples // ROWS)):
            item = chunk(config.run_id, f"actor-{rank}", seq, core.counters.policy_version, layout.obs_dim,
                         action_dim, rng)
            at = time.perf_counter()
            core.ingest(item)
            ingest_s += time.perf_counter() - at
            while core.has_work:
                at = time.perf_counter()
                core.work(schedule)
                work_s += time.perf_counter() - at
        wall = time.perf_counter() - started
        updates = core.counters.iteration if algo == "ppo" else core.algorithm.num_updates
        group.barrier()
        at = time.perf_counter()
        for _ in range(REDUCES):  # the collective alone, on the optimiser's real gradients
            group.average_gradients(core.algorithm.optimizer)
        reduce_ms = (time.perf_counter() - at) / REDUCES * 1e3
        out.put((rank, core.counters.accepted_samples, updates, ingest_s, work_s, wall, reduce_ms))
    finally:
        group.close()


def measure(algo: str, world: int, args: argparse.Namespace) -> dict[str, float]:
    ctx = mp.get_context("spawn")
    out = ctx.Queue()
    port = free_port()
    procs = [ctx.Process(target=rank_main, args=(algo, r, world, port, args, out)) for r in range(world)]
    for proc in procs:
        proc.start()
    try:
        results = []
        while len(results) < world:
            try:
                results.append(out.get(timeout=1.0))
            except queue.Empty:
                failed = [p.exitcode for p in procs if p.exitcode not in (None, 0)]
                if failed:
                    raise RuntimeError(f"a rank exited with {failed}") from None
    finally:
        for proc in procs:
            proc.join(timeout=60)
            if proc.is_alive():
                proc.kill()
    samples = sum(r[1] for r in results)
    updates = results[0][2]
    return {"samples": samples, "updates": updates,
            "ingest_per_s": samples / max(r[3] for r in results),
            "updates_per_s": updates / max(r[4] for r in results),
            "samples_per_s": samples / max(r[5] for r in results),
            "reduce_ms": max(r[6] for r in results)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algos", default="ppo,sac")
    parser.add_argument("--updates", type=int, default=8, help="PPO updates of the run")
    parser.add_argument("--batch", type=int, default=2048, help="PPO batch (the group's, split among the ranks)")
    parser.add_argument("--sac-updates", type=int, default=400)
    args = parser.parse_args()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"cores: {os.cpu_count()}, load average {load:.1f}; ranks are processes of one torch thread each")
    ratios = []
    for algo in args.algos.split(","):
        rows = {world: measure(algo, world, args) for world in WORLDS}
        for world, row in rows.items():
            print(f"{algo} learners {world}: {row['samples']:.0f} samples, {row['updates']:.0f} updates; "
                  f"ingest {row['ingest_per_s']:,.0f} samples/s, updates {row['updates_per_s']:.2f}/s, "
                  f"budget {row['samples_per_s']:,.0f} samples/s; gradient all-reduce {row['reduce_ms']:.2f} ms")
        two, one = rows[2], rows[1]
        ratio = {k: two[k] / one[k] for k in ("ingest_per_s", "updates_per_s", "samples_per_s")}
        ratios.append(ratio["samples_per_s"])
        print(f"{algo} 2 learners / 1: ingest {ratio['ingest_per_s']:.2f}x, updates/s {ratio['updates_per_s']:.2f}x, "
              f"budget samples/s {ratio['samples_per_s']:.2f}x")
    print(f"ratio 2 learners / 1 (learner-side samples/s, smallest): {min(ratios):.2f}x")


if __name__ == "__main__":
    main()
