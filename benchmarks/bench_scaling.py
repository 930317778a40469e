"""Aggregate env steps/s of 1, 2, 4 real actor processes over Zenoh, against as many raw env processes.

Each K: a Zenoh router process and K `pogrl actor` processes (the real service, `--connect` to the
router, one torch thread each), started as `pogrl train` starts them. This process plays learner and
scheduler on a client session: learner and scheduler liveliness tokens, the weights (a 2x32
tanh Gaussian policy, COPOS's size) published and served, a MixingState every 0.2 s that keeps the actors
stepping, and a subscriber that decodes every chunk and counts its new rows. After every actor has
sent a chunk and a warm-up, the new rows counted over `--seconds` are the aggregate actor rate.

Baseline, same run, same K: K processes stepping raw `SyncVectorEnv`s (same env, same number of
envs each, random actions) at once. Wall time throughout (aggregate throughput of many
processes); rounds alternate raw and actors and the best of each counts, but a shared machine
still moves these numbers: run it quiet. Last line: the ratio of the aggregate actor rate to the
aggregate raw rate at the largest K.

    python benchmarks/bench_scaling.py [--task hopper] [--actors 1,2,4] [--envs 4] [--seconds 10] [--rounds 2]
        [--write-docs]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import socket
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pogrl.proto import PROTOCOL_MAJOR, Keys, MixingState, PolicySpec, PolicyWeights, encode
from pogrl.proto.codec import chunk_decoder

RUN = "bench-scaling"
KEYS = Keys(RUN)


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _raw(task_id: str, envs: int, seconds: float, ready: Any, go: Any, out: Any) -> None:
    import gymnasium as gym

    os.setsid()  # its own session, as `pogrl train` starts each actor: the scheduler's autogroups then treat both alike

    from pogrl.actor.tasks import make_task

    task = make_task(task_id)
    vec = gym.vector.SyncVectorEnv([task.make_env for _ in range(envs)],
                                   autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    vec.action_space.seed(os.getpid())
    vec.reset(seed=os.getpid())
    actions = [vec.action_space.sample() for _ in range(64)]
    ready.set()
    go.wait()
    steps, started = 0, time.perf_counter()
    while time.perf_counter() - started < seconds:
        for row in actions:
            vec.step(row)
        steps += len(actions) * envs
    out.put(steps / (time.perf_counter() - started))
    vec.close()


def raw_aggregate(task_id: str, processes: int, envs: int, seconds: float) -> float:
    ctx = mp.get_context("spawn")
    go, out = ctx.Event(), ctx.Queue()
    ready = [ctx.Event() for _ in range(processes)]
    workers = [ctx.Process(target=_raw, args=(task_id, envs, seconds, ready[i], go, out), daemon=True)
               for i in range(processes)]
    for worker in workers:
        worker.start()
    for event in ready:
        event.wait(120)
    go.set()
    total = sum(out.get(timeout=seconds + 120) for _ in workers)
    for worker in workers:
        worker.join(10)
    return float(total)


def weights(config: Any) -> PolicyWeights:
    from pogrl.actor.core import task_layout
    from pogrl.policy.networks import PolicyNet, tensors_from_module

    layout = task_layout(config.make_task(), config.policy_history_length)
    spec = PolicySpec(kind="categorical" if layout.discrete else "gaussian", input_dim=layout.input_dim,
                      action_dim=layout.action_dim, hidden=[32, 32], activation="tanh")
    return PolicyWeights(v=PROTOCOL_MAJOR, run_id=RUN, version=0, iteration=0, spec=spec,
                         tensors=tensors_from_module(PolicyNet(spec)))


class FakeLearner:
    """Learner and scheduler as far as actors can tell: alive, weights served, mixing state sent, chunks counted."""

    def __init__(self, bus: Any, config: Any) -> None:
        self.bus = bus
        self.payload = encode(weights(config))
        self.counts: dict[str, int] = {}
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.decoder = chunk_decoder()  # chunks or (minor 8) bulks
        self.chunks = bus.subscribe(KEYS.all_chunks)
        bus.serve(KEYS.weights, lambda: self.payload)
        bus.token(KEYS.alive("learner", "bench"))
        bus.token(KEYS.alive("scheduler", "bench"))  # actors wait without one (a frozen MixingState)
        bus.publish(KEYS.weights, self.payload, reliable=True)
        self.threads = [threading.Thread(target=self._mixing, daemon=True),
                        threading.Thread(target=self._count, daemon=True)]
        for thread in self.threads:
            thread.start()

    def _mixing(self) -> None:
        seq = 0
        while not self.stop.wait(0.2):
            state = MixingState(v=PROTOCOL_MAJOR, run_id=RUN, seq=seq, global_samples=0, target_samples=10**12,
                                iteration=0, policy_version=0, p_partial=0.5, phase="training", paused=False,
                                accepting=True)
            self.bus.publish(KEYS.mixing, encode(state), reliable=True)
            seq += 1

    def _count(self) -> None:
        while not self.stop.is_set():
            sample = self.chunks.inbox.get(timeout=0.1)
            if sample is None:
                continue
            chunk = self.decoder.decode(sample.payload, RUN)
            with self.lock:
                self.counts[chunk.actor_id] = self.counts.get(chunk.actor_id, 0) + chunk.n_new

    def total(self) -> tuple[int, int]:
        with self.lock:
            return sum(self.counts.values()), len(self.counts)

    def close(self) -> None:
        self.stop.set()
        for thread in self.threads:
            thread.join(5)


def actor_aggregate(config_path: Path, config: Any, actors: int, seconds: float, warmup: float,
                    log_dir: Path) -> float:
    from pogrl.services.bus.zenoh_bus import connect_when_ready
    from pogrl.services.config.settings import BusSettings
    from pogrl.services.runtime.processes import ProcessGroup

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    group = ProcessGroup(log_dir / f"k{actors}")
    try:
        router = group.start("router", ["router", "--listen", endpoint])
        bus = connect_when_ready(BusSettings(mode="client", connect=[endpoint]), lambda: router.process.poll() is None)
        learner = FakeLearner(bus, config)
        try:
            for i in range(actors):
                group.start(f"actor-{i}", ["actor", "--config", str(config_path), "--connect", endpoint,
                                           "--index", str(i)])
            deadline = time.monotonic() + 300
            while learner.total()[1] < actors:
                if time.monotonic() > deadline or group.exited():
                    raise RuntimeError(f"actors did not start; see {group.log_dir}")
                time.sleep(0.2)
            time.sleep(warmup)
            before, started = learner.total()[0], time.perf_counter()
            time.sleep(seconds)
            after, elapsed = learner.total()[0], time.perf_counter() - started
            return (after - before) / elapsed
        finally:
            learner.close()
            bus.close()
    finally:
        group.stop_all()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="hopper")
    parser.add_argument("--actors", default="1,2,4")
    parser.add_argument("--envs", type=int, default=4, help="environments per actor (and per raw process)")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--warmup", type=float, default=3.0)
    parser.add_argument("--rounds", type=int, default=2, help="alternating rounds; the best of each counts")
    parser.add_argument("--logs", type=Path, default=Path(tempfile.gettempdir()) / "pogrl-bench-scaling",
                        help="the processes' logs")
    parser.add_argument("--write-docs", action="store_true")
    args = parser.parse_args()
    from pogrl.services.config.settings import build_config, dump_config

    counts = [int(k) for k in args.actors.split(",")]
    # PPO's config with the 2x32 tanh net of COPOS and unbounded policy lag: an on-policy actor without lag steps
    # one batch per policy version, and this stand-in learner publishes only version 0
    config = build_config({"run_id": RUN, "task": args.task, "algo": "ppo", "obs": "guided",
                           "ppo": {"hidden": [32, 32], "activation": "tanh"}, "max_policy_lag": 10**9,
                           "envs_per_actor": args.envs, "steps": 10**12, "stats_interval_s": 5.0})
    results: dict[int, tuple[float, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        config_path = Path(tmp) / "config.yaml"
        dump_config(config, config_path)
        for _ in range(args.rounds):
            for k in counts:
                raw = raw_aggregate(args.task, k, args.envs, args.seconds)
                actor = actor_aggregate(config_path, config, k, args.seconds, args.warmup, args.logs)
                best_raw, best_actor = results.get(k, (0.0, 0.0))
                results[k] = (max(best_raw, raw), max(best_actor, actor))
                print(f"{k} actor(s): aggregate {actor:,.0f} env-steps/s; {k} raw process(es): {raw:,.0f} "
                      f"env-steps/s; ratio {actor / raw:.2f}", flush=True)
    for k, (raw, actor) in results.items():
        print(f"best of {args.rounds}: {k} actor(s) {actor:,.0f} env-steps/s, {k} raw {raw:,.0f} env-steps/s, "
              f"ratio {actor / raw:.2f}")
    base = results[counts[0]][1]
    for k in counts[1:]:
        print(f"speed-up {counts[0]} -> {k} actors: {results[k][1] / base:.2f}x "
              f"(raw: {results[k][0] / results[counts[0]][0]:.2f}x) on {os.cpu_count()} cores")
    k = counts[-1]
    ratio = results[k][1] / results[k][0]
    if args.write_docs:
        from perfdoc import record

        cells = ", ".join(f"K={k}: {a:,.0f} (raw {r:,.0f})" for k, (r, a) in results.items())
        record("bench_scaling", f"`python benchmarks/bench_scaling.py --task {args.task} --actors {args.actors} "
               f"--envs {args.envs} --seconds {args.seconds}`",
               f"aggregate actor env-steps/s over Zenoh, {cells}; actor/raw at K={k}: {ratio:.2f}")
    print(f"ratio (aggregate actor / raw env rate at {k} processes): {ratio:.2f}")


if __name__ == "__main__":
    main()
