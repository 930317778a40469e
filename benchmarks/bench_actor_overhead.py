"""Actor env-steps/s (policy inference, views, chunk building and publishing) over raw vector-env steps/s.

Per task, the same environment and the same number of environments on both sides:

- raw: the vector env the actor steps (the task's own VectorEnv where it has one, as RockSample;
  otherwise `gym.vector.SyncVectorEnv` with same-step autoreset) stepped with random
  actions drawn before the clock starts (uniform in the bounds; `--raw-actions gaussian`: the
  untrained policy's distribution, for envs whose step cost depends on the action);
- actor: `ActorCore` stepping those environments with batched inference of the task's acting
  policy (2x32 tanh, the COPOS/TRPO network), building its messages (bulk mode, as actors run against
  a learner of protocol minor 8: one TrajectoryBulk per `chunk_rows * envs` rows; `--form chunk`:
  one TrajectoryChunk per chunk, the older form), encoding them (MessagePack) and publishing each on a
  bus. `--bus memory` (default) is the in-memory bus with a subscribed inbox; `--bus zenoh` is a
  real Zenoh peer session on loopback (multicast scouting off, explicit endpoint) with the
  subscriber in a second process.

Rounds alternate raw and actor and the best round of each counts. Both sides are timed by the
process's CPU time (`time.process_time`, Zenoh's threads included), which a shared, loaded
machine inflates far less than wall time; wall-time ratios are printed too. One thread per
process, as actors run. Target: actor / raw >= 0.85 on every task. Last line: the worst task's
ratio.

    python benchmarks/bench_actor_overhead.py [--tasks hopper,lunarlander-pomdp,rocksample-4-4]
        [--envs 4] [--steps 2000] [--rounds 5] [--bus memory|zenoh] [--raw-actions uniform|gaussian]
        [--form bulk|chunk] [--profile TASK | --sections TASK] [--write-docs]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import multiprocessing as mp
import os
import pstats
import time
from collections.abc import Callable
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import gymnasium as gym
import numpy as np
import torch

from pogrl.actor.core import ActorCore, ActorSettings
from pogrl.actor.tasks import Task, make_task
from pogrl.policy.acting import make_acting_policy
from pogrl.policy.networks import PolicyNet, tensors_from_module
from pogrl.proto import PROTOCOL_MAJOR, Keys, PolicySpec, PolicyWeights, encode

TASKS = ("hopper", "lunarlander-pomdp", "rocksample-4-4")
TARGET = 0.85
RUN = "bench"


class Clock:
    """Wall and CPU seconds of a block."""

    def __enter__(self) -> Clock:
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc: object) -> None:
        self.wall, self.cpu = time.perf_counter() - self.wall, time.process_time() - self.cpu


def vector_env(task: Task, envs: int) -> gym.vector.VectorEnv:
    """The vector env ActorCore builds for the task."""
    if task.make_vector_env is not None:
        return task.make_vector_env(envs)
    return gym.vector.SyncVectorEnv([task.make_env for _ in range(envs)],
                                    autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)


def raw_seconds(task: Task, envs: int, steps: int, seed: int, actions_from: str = "uniform") -> Clock:
    vec = vector_env(task, envs)
    space = vec.single_action_space
    rng = np.random.default_rng(seed)
    if isinstance(space, gym.spaces.Discrete):
        actions: np.ndarray = rng.integers(0, int(space.n), (steps, envs))
    else:
        assert isinstance(space, gym.spaces.Box)
        shape = (steps, envs, *space.shape)
        if actions_from == "uniform":
            actions = rng.uniform(space.low, space.high, shape).astype(space.dtype)
        else:  # what the untrained acting policy sends: N(~0, 1) per dimension, clipped to the bounds
            actions = np.clip(rng.normal(size=shape), space.low, space.high).astype(space.dtype)
    vec.reset(seed=seed)
    with Clock() as clock:
        for row in actions:
            vec.step(row)
    vec.close()
    return clock


def policy_weights(core: ActorCore) -> PolicyWeights:
    layout = core.layout
    kind = "categorical" if layout.discrete else "gaussian"
    spec = PolicySpec(kind=kind, input_dim=layout.input_dim, action_dim=layout.action_dim, hidden=[32, 32],
                      activation="tanh")
    net = PolicyNet(spec)
    return PolicyWeights(v=PROTOCOL_MAJOR, run_id=RUN, version=0, iteration=0, spec=spec,
                         tensors=tensors_from_module(net))


class Sink:
    """Where the actor's chunks go: a subscribed in-memory bus, or a Zenoh session to another process."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self.key = Keys(RUN).chunk("bench")
        self._process: Any = None
        if kind == "memory":
            from pogrl.services.bus.memory import MemoryBus, MemoryHub

            hub = MemoryHub()
            self.bus: Any = MemoryBus(hub)
            self.subscription = MemoryBus(hub).subscribe(Keys(RUN).all_chunks)
        else:
            from pogrl.services.bus.zenoh_bus import ZenohBus
            from pogrl.services.config.settings import BusSettings

            port = _free_port()
            endpoint = f"tcp/127.0.0.1:{port}"
            self.bus = ZenohBus(BusSettings(mode="peer", listen=[endpoint]))
            ready = mp.get_context("spawn").Event()
            self._process = mp.get_context("spawn").Process(target=_zenoh_sink, args=(endpoint, ready), daemon=True)
            self._process.start()
            if not ready.wait(30):
                raise RuntimeError("the Zenoh sink process did not start")
            time.sleep(0.5)  # let the subscription propagate to this session

    def publish(self, payload: bytes) -> None:
        self.bus.publish(self.key, payload, reliable=True)

    def drain(self) -> None:
        if self.kind == "memory":
            self.subscription.inbox.drain()

    def close(self) -> None:
        self.bus.close()
        if self._process is not None:
            self._process.terminate()
            self._process.join(10)


def _free_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _zenoh_sink(endpoint: str, ready: Any) -> None:
    """A subscriber process that only receives (the learner's side is bench_bus.py)."""
    import threading

    from pogrl.services.bus.zenoh_bus import ZenohBus
    from pogrl.services.config.settings import BusSettings

    bus = ZenohBus(BusSettings(mode="peer", connect=[endpoint]))
    subscription = bus.subscribe(Keys(RUN).all_chunks)
    ready.set()
    stop = threading.Event()
    try:
        while not stop.wait(0.05):
            subscription.inbox.drain()
    finally:
        bus.close()


BULK = True  # actors send TrajectoryBulk messages (`--form chunk`: TrajectoryChunk, as to a learner before minor 8)


def actor_seconds(task: Task, envs: int, steps: int, seed: int, sink: Sink,
                  wrap: Callable[[Callable[[], None]], None] | None = None) -> Clock:
    core = ActorCore(task, ActorSettings(RUN, "bench", num_envs=envs, history_length=4, chunk_rows=64, seed=seed))
    core.use_bulk(BULK)
    policy = make_acting_policy(policy_weights(core), seed)
    core.step(policy, 0.5)  # resets outside the clock, as raw's reset is

    def loop() -> None:
        for _ in range(steps - 1):
            for chunk in core.step(policy, 0.5):
                sink.publish(encode(chunk))

    with Clock() as clock:
        if wrap is None:
            loop()
        else:
            wrap(loop)
    clock.wall, clock.cpu = clock.wall * steps / (steps - 1), clock.cpu * steps / (steps - 1)
    sink.drain()
    core.close()
    return clock


def profile(task_id: str, envs: int, steps: int, sink: Sink) -> str:
    profiler = cProfile.Profile()

    def wrap(fn: Callable[[], None]) -> None:
        profiler.runcall(fn)

    actor_seconds(make_task(task_id), envs, steps, 0, sink, wrap)
    out = io.StringIO()
    stats = pstats.Stats(profiler, stream=out).sort_stats(os.environ.get("BENCH_SORT", "tottime"))
    stats.print_stats(int(os.environ.get("BENCH_TOP", "18")))
    return out.getvalue()


def sections(task_id: str, envs: int, steps: int, sink: Sink) -> str:
    """CPU µs per actor step in each part of ActorCore.step (each call wrapped in a timer)."""
    core = ActorCore(make_task(task_id), ActorSettings(RUN, "bench", num_envs=envs, history_length=4, seed=0))
    core.use_bulk(BULK)
    policy = make_acting_policy(policy_weights(core), 0)
    core.step(policy, 0.5)
    spent: dict[str, float] = {}

    def timed(owner: Any, name: str, label: str) -> None:
        inner = getattr(owner, name)

        def call(*args: Any, **kwargs: Any) -> Any:
            started = time.process_time()
            try:
                return inner(*args, **kwargs)
            finally:
                spent[label] = spent.get(label, 0.0) + time.process_time() - started

        setattr(owner, name, call)

    timed(core.envs, "step", "environments (vector env step)")
    timed(policy, "act", "policy inference (act)")
    timed(core, "_views", "views (observation models)")
    timed(core, "_push", "history window")
    timed(core, "_draw", "view draws")
    timed(core.history, "inputs", "policy inputs")
    timed(core.adder, "add", "adder (rows, chunks included)")
    timed(core.adder, "_chunk", "chunks (build)")
    timed(core.adder, "segments", "bulk segments (gather)")
    timed(core, "_emit", "bulk (build)")
    started = time.process_time()
    for _ in range(steps):
        for chunk in core.step(policy, 0.5):
            sink.publish(encode(chunk))
    total = time.process_time() - started
    built = spent.get("chunks (build)", 0.0) + spent.get("bulk segments (gather)", 0.0)
    spent["adder (rows, chunks included)"] -= built
    spent["adder (rows)"] = spent.pop("adder (rows, chunks included)")
    spent["rest of ActorCore.step and publishing"] = total - sum(spent.values())
    env = spent["environments (vector env step)"]
    lines = [f"{label:40s} {seconds / steps * 1e6:8.1f} µs" for label, seconds in
             sorted(spent.items(), key=lambda kv: -kv[1])]
    lines.append(f"actor overhead / environment time: {(total - env) / env:.0%}")
    core.close()
    return f"{task_id}, {envs} envs, CPU time per actor step:\n" + "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default=",".join(TASKS))
    parser.add_argument("--envs", type=int, default=4, help="environments per actor (both sides)")
    parser.add_argument("--steps", type=int, default=2000, help="vector steps per round")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--bus", choices=("memory", "zenoh"), default="memory")
    parser.add_argument("--raw-actions", choices=("uniform", "gaussian"), default="uniform",
                        help="raw side's random actions: uniform in the bounds, or the untrained Gaussian policy's "
                             "N(0, 1) clipped (some envs' step cost depends on the actions: LunarLander's engines)")
    parser.add_argument("--profile", default=None, help="print a cProfile of this task's actor loop and exit")
    parser.add_argument("--sections", default=None, help="print this task's CPU time per part of an actor step")
    parser.add_argument("--form", choices=("bulk", "chunk"), default="bulk",
                        help="TrajectoryBulk messages (protocol minor 8), or one TrajectoryChunk per chunk")
    parser.add_argument("--write-docs", action="store_true", help="record the result in docs/performance.md")
    args = parser.parse_args()
    global BULK
    BULK = args.form == "bulk"
    torch.set_num_threads(1)
    sink = Sink(args.bus)
    try:
        if args.profile:
            print(profile(args.profile, args.envs, args.steps, sink))
            return
        if args.sections:
            print(sections(args.sections, args.envs, args.steps, sink))
            return
        ratios: dict[str, tuple[float, float, float]] = {}
        for task_id in args.tasks.split(","):
            task = make_task(task_id)
            best = {"raw_cpu": np.inf, "raw_wall": np.inf, "actor_cpu": np.inf, "actor_wall": np.inf}
            for r in range(args.rounds):
                raw = raw_seconds(task, args.envs, args.steps, r, args.raw_actions)
                actor = actor_seconds(task, args.envs, args.steps, r, sink)
                for name, clock in (("raw", raw), ("actor", actor)):
                    best[f"{name}_cpu"] = min(best[f"{name}_cpu"], clock.cpu)
                    best[f"{name}_wall"] = min(best[f"{name}_wall"], clock.wall)
            n = args.envs * args.steps
            raw_rate, actor_rate = n / best["raw_cpu"], n / best["actor_cpu"]
            ratio = best["raw_cpu"] / best["actor_cpu"]
            ratios[task_id] = (raw_rate, actor_rate, ratio)
            print(f"{task_id:20s} raw {raw_rate:9.0f} env-steps/s  actor {actor_rate:9.0f} env-steps/s  "
                  f"ratio {ratio:.3f}  (wall time: raw {n / best['raw_wall']:.0f}, actor {n / best['actor_wall']:.0f}, "
                  f"ratio {best['raw_wall'] / best['actor_wall']:.3f})", flush=True)
    finally:
        sink.close()
    worst = min(r for _, _, r in ratios.values())
    if args.write_docs:
        from perfdoc import record

        cells = ", ".join(f"{t} {a:.0f}/{w:.0f} = {r:.2f}" for t, (w, a, r) in ratios.items())
        record(f"bench_actor_overhead --envs {args.envs} --bus {args.bus} --raw-actions {args.raw_actions}",
               f"`python benchmarks/bench_actor_overhead.py --envs {args.envs} --steps {args.steps} --rounds "
               f"{args.rounds} --bus {args.bus} --raw-actions {args.raw_actions} --form {args.form}`",
               f"actor/raw env-steps/s (CPU time), {args.envs} envs: {cells}; worst {worst:.2f} (target {TARGET})")
    print(f"ratio (worst task, actor / raw, target >= {TARGET}): {worst:.3f}")


if __name__ == "__main__":
    main()
