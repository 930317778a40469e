"""After a weight broadcast every live actor acts with the new version, whether the put reached it or
it had to fetch the weights by query (a lost broadcast)."""

from __future__ import annotations

import itertools
import threading
from collections import defaultdict

import msgspec
import pytest

from pogrl.actor.core import task_layout
from pogrl.proto import PROTOCOL_MAJOR, Keys, MixingState, PolicyWeights, encode
from pogrl.proto.codec import chunk_decoder
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import build_config
from pogrl.services.roles.actor_service import ActorService
from pogrl.services.roles.learner_service import build_core
from tests.integration.processes import wait_for

ACTORS = 3


def mixing(version: int, seq: int) -> bytes:
    return encode(MixingState(v=PROTOCOL_MAJOR, run_id="run", seq=seq, global_samples=0, target_samples=10**9,
                              iteration=version, policy_version=version, p_partial=0.0, phase="training",
                              paused=False, accepting=True))


@pytest.mark.parametrize("delivery", ["put", "query only"])
@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_every_live_actor_acts_with_the_new_version(algo: str, delivery: str) -> None:
    task = "gym:Pendulum-v1" if algo == "sac" else "cartpole"
    config = build_config({"task": task, "algo": algo, "actors": ACTORS, "envs_per_actor": 2, "chunk_rows": 4,
                           "steps": 10**9})  # the budget its MixingState fixture announces
    core = build_core(config, "learner", task_layout(config.make_task(), config.policy_history_length),
                      config.make_task())
    hub, keys = MemoryHub(), Keys("run")
    learner = MemoryBus(hub)  # the test plays learner and scheduler
    current: list[PolicyWeights] = [core.weights()]
    learner.serve(keys.weights, lambda: encode(current[0]))
    learner.token(keys.alive("learner", "learner"))
    learner.token(keys.alive("scheduler", "scheduler"))
    chunks = learner.subscribe(keys.all_chunks)
    stop = threading.Event()
    actors = [ActorService(MemoryBus(hub), config, f"actor-{i}", i) for i in range(ACTORS)]
    threads = [threading.Thread(target=a.run, args=(stop,), daemon=True) for a in actors]
    versions: dict[str, list[int]] = defaultdict(list)  # each actor's chunk versions, in publishing order
    seq = itertools.count()

    def collect() -> None:
        for sample in chunks.inbox.drain():
            chunk = chunk_decoder().decode(sample.payload, "run")  # chunks or bulks: their version
            versions[chunk.actor_id].append(chunk.policy_version)

    def all_acted_with(version: int) -> bool:
        learner.publish(keys.mixing, mixing(version, seq=next(seq)))
        collect()
        return all(version in versions[f"actor-{i}"] for i in range(ACTORS))

    for thread in threads:
        thread.start()
    try:
        wait_for(lambda: all_acted_with(0), 30, "every actor acting with version 0")
        for version in (1, 2):
            current[0] = msgspec.structs.replace(current[0], version=version, iteration=version)
            if delivery == "put":
                learner.publish(keys.weights, encode(current[0]), reliable=True)
            wait_for(lambda v=version: all_acted_with(v), 30, f"every actor acting with version {version}")
            print(f"injected: weights version {version} ({delivery}); observed: every actor's chunks carry it")
    finally:
        stop.set()
        for thread in threads:
            thread.join(timeout=30)
        learner.close()
    for actor, seen in versions.items():
        assert seen == sorted(seen), actor  # once on a new version, an actor never acts with an older one
    assert all(a.link.policy is not None and a.link.policy.version == 2 for a in actors)
