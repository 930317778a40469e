"""Learner ingest capacity over Zenoh on loopback, as a multiple of this machine's raw env rate.

Topology as `pogrl train` runs it: a Zenoh router process (tcp on 127.0.0.1, multicast scouting
off, explicit endpoints), the learner as a client session in this process, and K synthetic actor
processes as client sessions. Each actor publishes pre-built messages of the task's real shape
(reliable, as actors do: blocking congestion control) as fast as it can: TrajectoryBulk messages
cut as an actor of protocol minor 8 cuts them (once its chunks hold `chunk_rows * envs_per_actor`
rows, the task preset's envs: 32 boards for RockSample), or with `--form chunk` one TrajectoryChunk per
message (the older form). The learner drains its inbox on its own thread, decodes every message
with the validating decoder, checks it against the run (`ChunkCheck`) and hands it to the
learner core the run config builds (`build_core`), exactly as `LearnerService.run` does: SAC's
replay for continuous tasks, COPOS's on-policy batch for discrete ones (`--learner` forces one; the
on-policy core here never updates, so its batch grows without bound). Ingest rate = accepted
transitions / (last accepted - first received), and over the learner loop's busy time (decode +
ingest); the same decode + ingest without the bus (best of 3) gives the learner's CPU bound.

Baseline, same run: the machine's combined raw env rate = cores x the env-steps per CPU-second of
one process stepping the vector env an actor of the task steps (the task's own, VectorRockSample
for RockSample; else a same-step-autoreset `SyncVectorEnv`), of the preset's environments per
actor, with random actions. Both sides are
counted per CPU-second (`time.process_time`; the learner's includes its Zenoh threads), which a
shared, loaded machine distorts far less than wall time; wall-time rates are printed too.

Then the weight broadcast: the learner publishes a 2x256 SAC policy (`--broadcasts` times,
reliable); every actor process decodes it, rebuilds the acting policy and answers with a Stats
message carrying its receive time; latency = receive - send (one machine, one clock). And the
message sizes.

Targets: ingest >= 20x the combined raw env rate; broadcast p99 < 50 ms. Last line: the worst
task's ingest multiple.

    python benchmarks/bench_bus.py [--tasks hopper,rocksample-4-4] [--actors 2] [--chunks 200]
        [--form bulk|chunk] [--learner auto|copos|sac] [--broadcasts 100] [--write-docs]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import socket
import threading
import time
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import msgspec
import numpy as np

from pogrl.proto import (
    PROTOCOL_MAJOR,
    Decoder,
    Keys,
    MixingState,
    NDArray,
    PolicyWeights,
    SampleReport,
    Stats,
    TrajectoryBulk,
    TrajectoryChunk,
    encode,
)
from pogrl.proto.bulk import bulk_of

RUN = "bench"
KEYS = Keys(RUN)
INGEST_TARGET = 20.0
P99_TARGET_MS = 50.0
ROWS = 64  # the default chunk_rows
BULK = True  # messages are TrajectoryBulk (`--form chunk`: TrajectoryChunk, what a learner before minor 8 takes)
CONTEXT = 4  # the default history length


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def bus_settings(mode: str, endpoint: str) -> Any:
    from pogrl.services.config.settings import BusSettings

    if mode == "router":
        return BusSettings(mode="router", listen=[endpoint])
    return BusSettings(mode="client", connect=[endpoint], connect_timeout_s=10.0)


# --- the shapes of real traffic ---------------------------------------------------------------

def task_chunks(task_id: str, actor_id: str, rng: np.random.Generator) -> list[TrajectoryChunk]:
    """One episode of the task's chunks as an actor cuts it: RockSample's random-policy episodes are a
    handful of steps (one chunk each), MuJoCo's run on in 64-row chunks with 4 context rows."""
    from pogrl.actor.core import task_layout
    from pogrl.actor.tasks import make_task

    layout = task_layout(make_task(task_id), CONTEXT)
    steps = 6 if task_id.startswith("rocksample") else 1000
    chunks, first = [], 0
    while first < steps:
        ctx = min(CONTEXT, first)
        new = min(ROWS, steps - first)
        rows = ctx + new
        end = first + new == steps
        full = rng.normal(size=(rows + 1, layout.obs_dim)).astype(np.float32)
        if layout.discrete:
            actions = rng.integers(0, layout.action_dim, rows)
        else:
            actions = rng.uniform(-1, 1, (rows, layout.action_dim)).astype(np.float32)
        terminated = np.zeros(rows, bool)
        terminated[-1] = end
        chunks.append(TrajectoryChunk(
            v=PROTOCOL_MAJOR, run_id=RUN, actor_id=actor_id, env_index=0, episode_id=0, seq=0, policy_version=0,
            first_step=first, n_context=ctx, full_obs=NDArray.from_numpy(full),
            partial_obs=NDArray.from_numpy(full * 0.5), acted_partial=NDArray.from_numpy(rng.random(rows + 1) < 0.5),
            actions=NDArray.from_numpy(actions), log_probs=NDArray.from_numpy(-rng.random(rows).astype(np.float32)),
            rewards=NDArray.from_numpy(rng.normal(size=rows).astype(np.float32)),
            terminated=NDArray.from_numpy(terminated), truncated=NDArray.from_numpy(np.zeros(rows, bool)),
        ))
        first += new
    return chunks


def preset_envs(task_id: str) -> int:
    """Environments per actor of the task's preset (32 boards for RockSample)."""
    from pogrl.services.config.settings import RunConfig

    return RunConfig(task=task_id).envs_per_actor


def payloads(task_id: str, actor_id: str, count: int, bulk: bool = True) -> list[bytes]:
    """`count` encoded messages of successive episodes with distinct seqs (the learner counts each once):
    chunks, or bulks of them cut at `ROWS * envs` rows as an actor cuts them."""
    episode = task_chunks(task_id, actor_id, np.random.default_rng(hash(actor_id) % 2**32))
    cut = ROWS * preset_envs(task_id) if bulk else 0
    out: list[bytes] = []
    chunks: list[TrajectoryChunk] = []
    index = 0
    while len(out) < count:
        template = episode[index % len(episode)]
        chunks.append(msgspec.structs.replace(template, seq=index, episode_id=index // len(episode),
                                              env_index=index % 32))
        index += 1
        if sum(c.n_rows for c in chunks) >= cut:
            out.append(encode(bulk_of(chunks, len(out)) if bulk else chunks[0]))
            chunks = []
    return out


def core_kind(task_id: str, learner: str) -> str:
    """sac (the replay) for continuous tasks, copos (the on-policy batch) for discrete ones, unless forced."""
    if learner != "auto":
        return learner
    from pogrl.actor.core import task_layout
    from pogrl.actor.tasks import make_task

    return "copos" if task_layout(make_task(task_id), CONTEXT).discrete else "sac"


def learner_core(task_id: str, learner: str) -> tuple[Any, Any, Decoder[Any]]:
    """The learner core, its ChunkCheck and its chunk decoder, as LearnerService builds them."""
    from pogrl.actor.core import task_layout
    from pogrl.services.config.settings import RunConfig
    from pogrl.services.roles.learner_service import build_chunk_check, build_core

    big = 10**12
    config = RunConfig(run_id=RUN, task=task_id, algo=core_kind(task_id, learner), obs="full", steps=big,
                       copos={"batch_steps": big}, sac={"buffer_size": 1_000_000, "learning_starts": big})
    task = config.make_task()
    layout = task_layout(task, config.policy_history_length)
    check = build_chunk_check(config, layout, task)
    decoder: Decoder[Any] = Decoder(TrajectoryChunk | TrajectoryBulk,  # type: ignore[arg-type]
                                    max_bytes=max(check.max_bytes, check.max_bulk_bytes))
    return build_core(config, "learner", layout, task), check, decoder


def sac_weights() -> PolicyWeights:
    """The 2x256 squashed-Gaussian policy of SAC on Hopper's history input (60 inputs, 3 actions)."""
    from pogrl.learner.sac import SACConfig, policy_spec, squashed_policy
    from pogrl.policy.history import HistoryLayout
    from pogrl.policy.networks import tensors_from_module

    layout = HistoryLayout(obs_dim=11, action_dim=3, discrete=False, length=CONTEXT)
    spec = policy_spec(layout, SACConfig())
    return PolicyWeights(v=PROTOCOL_MAJOR, run_id=RUN, version=0, iteration=0, spec=spec,
                         tensors=tensors_from_module(squashed_policy(spec)))


# --- processes --------------------------------------------------------------------------------

def _router(endpoint: str, stop: Any) -> None:
    from pogrl.services.bus.zenoh_bus import ZenohBus

    bus = ZenohBus(bus_settings("router", endpoint))
    try:
        stop.wait()
    finally:
        bus.close()


def _stats(actor_id: str, version: int, counters: dict[str, float]) -> bytes:
    return encode(Stats(v=PROTOCOL_MAJOR, run_id=RUN, role="actor", process_id=actor_id, host="bench", pid=os.getpid(),
                        time=time.time(), policy_version=version, steps=0, counters=counters))


def _actor(endpoint: str, actor_id: str, task_ids: list[str], count: int, ready: Any, go: Any, stop: Any) -> None:
    """Per task: publish `count` chunks when `go` is set, then report; then answer weight broadcasts."""
    import torch

    from pogrl.policy.acting import make_acting_policy
    from pogrl.services.bus.zenoh_bus import ZenohBus

    torch.set_num_threads(1)
    bus = ZenohBus(bus_settings("client", endpoint))
    try:
        weights = bus.subscribe(KEYS.weights)
        decoder = Decoder(PolicyWeights)
        ready.set()
        for index, task_id in enumerate(task_ids):
            batch = payloads(task_id, actor_id, count, BULK)
            go[index].wait()
            started = time.perf_counter()
            for payload in batch:
                bus.publish(KEYS.chunk(actor_id), payload, reliable=True)
            elapsed = time.perf_counter() - started
            bus.publish(KEYS.stats("actor", actor_id), _stats(actor_id, 0, {"publish_s": elapsed}), reliable=True)
        while not stop.is_set():
            sample = weights.inbox.get(timeout=0.1)
            if sample is None:
                continue
            received = time.time()
            message = decoder.decode(sample.payload, RUN)
            decoded = time.time()
            make_acting_policy(message, 0)
            built = time.time()
            bus.publish(KEYS.stats("actor", actor_id),
                        _stats(actor_id, message.version, {"received": received, "decoded": decoded, "built": built}),
                        reliable=True)
    finally:
        bus.close()


def raw_core_rate(task_id: str, steps: int = 1500, rounds: int = 3) -> float:
    """Raw env-steps per CPU-second of one process stepping the vector env an actor of the task steps (the
    task's own where it has one, as VectorRockSample), the preset's environments, random actions, best round."""
    import gymnasium as gym

    from pogrl.actor.tasks import make_task

    task, envs = make_task(task_id), preset_envs(task_id)
    vec = task.make_vector_env(envs) if task.make_vector_env is not None else gym.vector.SyncVectorEnv(
        [task.make_env for _ in range(envs)], autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    vec.action_space.seed(0)
    actions = [vec.action_space.sample() for _ in range(steps)]
    best = 0.0
    for r in range(rounds):
        vec.reset(seed=r)
        started = time.process_time()
        for row in actions:
            vec.step(row)
        best = max(best, envs * steps / (time.process_time() - started))
    vec.close()
    return best


# --- the learner side -------------------------------------------------------------------------

def ingest_cpu(task_id: str, learner: str, count: int, rounds: int = 3) -> float:
    """Transitions per CPU-second of decode + ingest on payloads already in memory (the learner's CPU bound)."""
    best = 0.0
    for _ in range(rounds):
        core, check, decoder = learner_core(task_id, learner)
        batch = payloads(task_id, "cpu", count, BULK)
        started, accepted = time.process_time(), 0
        for payload in batch:
            chunk = decoder.decode(payload, RUN)
            check.check(chunk, "cpu")
            core.ingest(chunk)
            accepted += chunk.n_new
        best = max(best, accepted / (time.process_time() - started))
    return best


def ingest_over_bus(bus: Any, task_id: str, learner: str, actors: int, count: int, go: Any,
                    reports: Any) -> dict[str, float]:
    core, check, decoder = learner_core(task_id, learner)
    wake = threading.Event()
    chunks = bus.subscribe(KEYS.all_chunks, wake=wake)
    time.sleep(1.0)  # the subscription reaches the router
    expected = actors * count
    processed = accepted = backlog = 0
    first = last = busy = cpu_first = cpu_last = 0.0
    go.set()
    deadline = time.monotonic() + 600
    while processed < expected and time.monotonic() < deadline:
        wake.wait(0.5)
        wake.clear()
        samples = chunks.inbox.drain()
        if samples and not first:
            first, cpu_first = time.perf_counter(), time.process_time()
        backlog = max(backlog, len(samples))
        started = time.perf_counter()
        for sample in samples:
            chunk = decoder.decode(sample.payload, RUN)
            check.check(chunk, sample.key.rsplit("/", 1)[-1])
            core.ingest(chunk)
            accepted += chunk.n_new
            processed += 1
        if samples:
            last, cpu_last = time.perf_counter(), time.process_time()
            busy += last - started
    chunks.close()
    publish = [msgspec.msgpack.decode(s.payload, type=Stats).counters["publish_s"]
               for s in _take(reports, actors, 30.0)]
    sent = actors * count
    return {"rate": accepted / max(cpu_last - cpu_first, 1e-9), "wall_rate": accepted / max(last - first, 1e-9),
            "busy_rate": accepted / max(busy, 1e-9),
            "processed": processed, "expected": expected,
            "backlog": backlog, "publish_rate": sent / max(publish) if publish else float("nan"),
            "rows": accepted / max(processed, 1)}


def _take(subscription: Any, n: int, timeout: float) -> list[Any]:
    out, deadline = [], time.monotonic() + timeout
    while len(out) < n and time.monotonic() < deadline:
        sample = subscription.inbox.get(timeout=0.1)
        if sample is not None:
            out.append(sample)
    return out


def broadcast(bus: Any, actors: int, count: int, reports: Any) -> dict[str, Any]:
    weights = sac_weights()
    decoder = Decoder(Stats)
    sent: dict[int, float] = {}
    latencies: dict[str, list[float]] = {"received": [], "decoded": [], "built": []}
    for version in range(1, count + 1):
        payload = encode(msgspec.structs.replace(weights, version=version))
        sent[version] = time.time()
        bus.publish(KEYS.weights, payload, reliable=True)
        for sample in _take(reports, actors, 5.0):
            stats = decoder.decode(sample.payload, RUN)
            for name in latencies:
                latencies[name].append(stats.counters[name] - sent[stats.policy_version])
        time.sleep(0.01)
    return {name: np.asarray(values) * 1e3 for name, values in latencies.items()}


def sizes() -> dict[str, int]:
    from pogrl.actor.core import task_layout
    from pogrl.actor.tasks import make_task
    from pogrl.policy.networks import PolicyNet, tensors_from_module
    from pogrl.proto import PolicySpec

    out = {}
    for task_id in ("hopper", "lunarlander-pomdp", "rocksample-4-4"):
        chunks = task_chunks(task_id, "a", np.random.default_rng(0))
        typical = chunks[min(1, len(chunks) - 1)]  # a mid-episode chunk (RockSample: the whole episode)
        out[f"chunk {task_id} ({typical.n_rows} rows)"] = len(encode(typical))
    layout = task_layout(make_task("hopper"), CONTEXT)
    spec = PolicySpec(kind="gaussian", input_dim=layout.input_dim, action_dim=layout.action_dim, hidden=[32, 32],
                      activation="tanh")
    small = PolicyWeights(v=PROTOCOL_MAJOR, run_id=RUN, version=1, iteration=1, spec=spec,
                          tensors=tensors_from_module(PolicyNet(spec)))
    out["weights 2x32 tanh (COPOS/TRPO, Hopper)"] = len(encode(small))
    out["weights 2x256 squashed (SAC, Hopper)"] = len(encode(sac_weights()))
    out["MixingState"] = len(encode(MixingState(v=PROTOCOL_MAJOR, run_id=RUN, seq=10**6, global_samples=10**6,
                                                target_samples=10**6, iteration=500, policy_version=500, p_partial=0.5,
                                                phase="training", paused=False, accepting=True)))
    out["SampleReport"] = len(encode(SampleReport(v=PROTOCOL_MAJOR, run_id=RUN, learner_id="learner",
                                                  accepted_samples=10**6, iteration=500, policy_version=500,
                                                  accepting=True, done=False, episodes=1000, return_last40=1234.5,
                                                  dropped={}, duplicates=0)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default="hopper,rocksample-4-4")
    parser.add_argument("--actors", type=int, default=2, help="synthetic actor processes")
    parser.add_argument("--chunks", type=int, default=None,
                        help="messages each actor publishes per task (default: 200 bulks, or 3000 chunks)")
    parser.add_argument("--form", choices=("bulk", "chunk"), default="bulk",
                        help="TrajectoryBulk messages (protocol minor 8), or one TrajectoryChunk per message")
    parser.add_argument("--learner", choices=("auto", "copos", "sac"), default="auto")
    parser.add_argument("--broadcasts", type=int, default=100)
    parser.add_argument("--write-docs", action="store_true")
    args = parser.parse_args()
    global BULK
    BULK = args.form == "bulk"
    count = args.chunks or (200 if BULK else 3000)
    import torch

    from pogrl.services.bus.zenoh_bus import ZenohBus

    torch.set_num_threads(1)
    tasks = args.tasks.split(",")
    cores = os.cpu_count() or 1
    per_core = {task: raw_core_rate(task) for task in tasks}
    raw = {task: cores * rate for task, rate in per_core.items()}
    for task, rate in raw.items():
        print(f"baseline: combined raw env rate, {task}: {cores} cores x {per_core[task]:,.0f} steps per CPU-second "
              f"({preset_envs(task)} envs, random actions) = {rate:,.0f} steps/s", flush=True)
    cpu = {task: ingest_cpu(task, args.learner, min(count, 2000)) for task in tasks}

    ctx = mp.get_context("spawn")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    stop = ctx.Event()
    router = ctx.Process(target=_router, args=(endpoint, stop), daemon=True)
    router.start()
    time.sleep(1.0)
    ready = [ctx.Event() for _ in range(args.actors)]
    go = [ctx.Event() for _ in tasks]
    actors = [ctx.Process(target=_actor, args=(endpoint, f"actor-{i}", tasks, count, ready[i], go, stop),
                          daemon=True) for i in range(args.actors)]
    results: dict[str, dict[str, float]] = {}
    try:
        from pogrl.services.bus.zenoh_bus import connect_when_ready

        bus: ZenohBus = connect_when_ready(bus_settings("client", endpoint), router.is_alive)
        try:
            reports = bus.subscribe(KEYS.all_stats)
            for actor in actors:
                actor.start()
            for event in ready:
                if not event.wait(120):
                    raise RuntimeError("an actor process did not start")
            for index, task in enumerate(tasks):
                results[task] = ingest_over_bus(bus, task, args.learner, args.actors, count, go[index], reports)
                r = results[task]
                print(f"{task}: learner ({core_kind(task, args.learner)} core) ingested {r['processed']:.0f}/"
                      f"{r['expected']:.0f} {'bulks' if BULK else 'chunks'} ({r['rows']:.1f} new rows each) from "
                      f"{args.actors} actors over "
                      f"Zenoh at {r['rate']:,.0f} transitions per learner CPU-second (wall time: {r['wall_rate']:,.0f} "
                      f"transitions/s, {r['busy_rate']:,.0f} over its loop's busy time); actors "
                      f"published {r['publish_rate']:,.0f} messages/s; largest inbox backlog {r['backlog']:.0f}; "
                      f"learner CPU bound without the bus {cpu[task]:,.0f} transitions/s", flush=True)
            time.sleep(0.5)
            reports.inbox.drain()
            latency = broadcast(bus, args.actors, args.broadcasts, reports)
        finally:
            bus.close()
    finally:
        stop.set()
        for process in [*actors, router]:
            process.join(15)
            if process.is_alive():
                process.terminate()
    weights_bytes = len(encode(sac_weights()))
    lines = []
    for name, values in latency.items():
        if len(values):
            p50, p99 = np.percentile(values, [50, 99])
            lines.append(f"{name} p50 {p50:.1f} ms, p99 {p99:.1f} ms")
    print(f"weight broadcast, 2x256 SAC policy ({weights_bytes:,} bytes), {args.broadcasts} x {args.actors} "
          f"receivers, publish to: " + "; ".join(lines))
    p99 = float(np.percentile(latency["decoded"], 99)) if len(latency["decoded"]) else float("nan")
    print(f"broadcast p99 (decoded at the actor) {p99:.1f} ms, target < {P99_TARGET_MS:.0f} ms: "
          f"{'met' if p99 < P99_TARGET_MS else 'NOT met'}")
    message_sizes = sizes()
    for name, size in message_sizes.items():
        print(f"message size: {name}: {size:,} bytes")
    multiples = {task: results[task]["rate"] / raw[task] for task in tasks}
    for task, multiple in multiples.items():
        print(f"{task}: ingest {results[task]['rate']:,.0f} / raw {raw[task]:,.0f} = {multiple:.1f}x "
              f"(CPU bound {cpu[task] / raw[task]:.1f}x)")
    worst = min(multiples.values())
    if args.write_docs:
        from perfdoc import record

        cells = "; ".join(f"{t} ({core_kind(t, args.learner)} core): {results[t]['rate']:,.0f} tr/s = {m:.1f}x "
                          f"raw {raw[t]:,.0f} (CPU bound {cpu[t] / raw[t]:.1f}x)" for t, m in multiples.items())
        record("bench_bus", f"`python benchmarks/bench_bus.py --actors {args.actors} --chunks {count} --form "
               f"{args.form} --learner {args.learner}`",
               f"ingest over Zenoh {cells} (target 20x); 2x256 weights "
               f"({weights_bytes:,} B) broadcast p50/p99 " + ", ".join(lines) + " (target p99 < 50 ms)")
    print(f"ratio (worst task, learner ingest / combined raw env rate, target >= {INGEST_TARGET:.0f}): {worst:.1f}")


if __name__ == "__main__":
    main()
