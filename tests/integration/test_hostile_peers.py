"""Well-formed messages no honest peer sends, put on a live run's bus (real processes, real Zenoh on loopback):
each is rejected and counted under its reason, and the run still spends its budget exactly, with an honest
result."""

from __future__ import annotations

import json
import subprocess
import time
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
import yaml

from pogrl.core import Bus
from pogrl.proto import (
    PROTOCOL_MAJOR,
    Command,
    Decoder,
    Keys,
    MixingState,
    NDArray,
    PolicyWeights,
    SampleReport,
    Stats,
    TrajectoryChunk,
    encode,
)
from pogrl.services.bus.zenoh_bus import ZenohBus
from pogrl.services.config.settings import BusSettings, load_config
from pogrl.services.runtime.launcher import ENDPOINT_FILE
from tests.integration.open_bus import open_run
from tests.integration.processes import interrupt, train_command, wait_for
from tests.zero_chunk import zero_chunk

RUN = "hostile"
STEPS, CHUNK_ROWS = 6000, 64
LONG_STEPS = 30_000  # long enough for the flood to run beside the training
FLOOD_S = 5.0


def chunk(rows: int, obs_dim: int = 4, actor_id: str = "intruder", seq: int = 0, **fields: Any) -> TrajectoryChunk:
    """A chunk that decodes, with CartPole's sizes unless told otherwise."""
    return zero_chunk(RUN, rows, obs_dim, actor_id, seq, **fields)


def report(accepted: int, done: bool = False) -> SampleReport:
    return SampleReport(v=PROTOCOL_MAJOR, run_id=RUN, learner_id="learner", accepted_samples=accepted, iteration=1,
                        policy_version=1, accepting=True, done=done, episodes=0, return_last40=None, dropped={},
                        duplicates=0)


def forgeries(keys: Keys) -> dict[str, tuple[str, bytes]]:
    """name -> (key, payload): each decodes, and each is something the run's own peers never send."""
    bad_action = chunk(8, actions=NDArray.from_numpy(np.array([0, 1, 0, 99, 0, 1, 0, 1], np.int64)))
    return {
        "action_index_99": (keys.chunk("intruder"), encode(bad_action)),
        "rows_30000": (keys.chunk("intruder"), encode(chunk(30_000, seq=1))),
        "rows_over_chunk_rows": (keys.chunk("intruder"), encode(chunk(CHUNK_ROWS + 1, seq=2))),
        "obs_65_dims": (keys.chunk("intruder"), encode(chunk(4, obs_dim=65, seq=3))),
        "forged_actor_id": (keys.chunk("intruder"), encode(chunk(4, actor_id="actor-0", seq=10_000))),
        "past_time_limit": (keys.chunk("intruder"), encode(msgspec.structs.replace(chunk(8, seq=4), first_step=495))),
        "report_2_64": (keys.report, encode(report(2**64 - 1))),
        "report_done_early": (keys.report, encode(report(100, done=True))),
    }


def flood(bus: Bus, keys: Keys, seconds: float) -> int:
    """Forged chunks (another actor's id on the intruder's key) and forged reports, as fast as one
    process can put them, for `seconds`."""
    chunk_payload = encode(chunk(4, actor_id="actor-0", seq=20_000))
    report_payload = encode(report(2**63))
    sent, deadline = 0, time.monotonic() + seconds
    while time.monotonic() < deadline:
        bus.publish(keys.chunk("intruder"), chunk_payload)
        bus.publish(keys.report, report_payload)
        sent += 2
    return sent


def latest_stats(bus_stats: Any, into: dict[str, dict[str, float]]) -> None:
    for sample in bus_stats.inbox.drain():
        try:
            message = Decoder(Stats).decode(sample.payload, RUN)
        except Exception:
            continue
        into[f"{message.role}/{message.process_id}"] = dict(message.counters)


def test_forgeries_that_decode_are_rejected_by_meaning_and_the_run_stays_exact(tmp_path: Path) -> None:
    keys = Keys(RUN)
    config = {"run_id": RUN, "task": "cartpole", "mask": "1,3", "steps": STEPS,
              "actors": 1, "envs_per_actor": 2, "chunk_rows": CHUNK_ROWS,
              "ppo": {"batch_steps": 512, "minibatches": 4, "epochs": 1}}
    with open_run(tmp_path, config, subscribe=(keys.all_stats,)) as run:
        bus, run_dir, procs, stats = run.bus, run.run_dir, run.procs, run.subscriptions[keys.all_stats]
        metrics = run_dir / "metrics.jsonl"
        wait_for(lambda: metrics.exists() and metrics.read_text().count("\n") >= 1, 120, "a first iteration")
        sent = forgeries(keys)
        for key, payload in sent.values():
            bus.publish(key, payload, reliable=True)
        flooded = flood(bus, keys, FLOOD_S)
        print(f"injected: {len(sent)} forgeries ({', '.join(sent)}) and a {FLOOD_S:.0f} s flood of {flooded}")
        summary_path = run_dir / "summary.json"
        wait_for(summary_path.exists, 240, "the run to finish despite the forgeries")
        summary = json.loads(summary_path.read_text())
        counters: dict[str, dict[str, float]] = {}
        wait_for(lambda: (latest_stats(stats, counters), counters.get("scheduler/scheduler", {}).get(
            "rejected/counter", 0) >= 2)[1], 30, "the scheduler's Stats with its rejections")
        print(f"observed: summary {summary}; scheduler {counters.get('scheduler/scheduler')}")
        dropped = summary["dropped"]
        assert dropped.get("action_range", 0) == 1
        assert dropped.get("oversized", 0) >= 1  # 30,000 rows: refused before it was copied
        assert dropped.get("episode", 0) == 2  # 65 rows, and steps past CartPole's 500
        assert dropped.get("spec", 0) == 1
        assert dropped.get("key", 0) >= 2  # the forged actor id, and the flood's
        assert STEPS <= summary["global_samples"] < STEPS + CHUNK_ROWS
        assert summary["return_last40"] <= 500  # CartPole's most
        assert all(p.poll() is None for p in procs[1:]) or all(p.returncode == 0 for p in procs[1:])
        assert counters["scheduler/scheduler"]["rejected/counter"] >= 2


def every_forgery(keys: Keys, weights: PolicyWeights) -> dict[str, tuple[str, bytes]]:
    """What a compromised actor-0 credential may try: its own chunk key with chunks no honest actor makes,
    and every channel it has no right to put on."""
    own = keys.chunk("actor-0")
    bias = {name: NDArray.from_numpy(np.full(tuple(array.shape), 50.0, np.float32))
            for name, array in weights.tensors.items()}
    forged_weights = msgspec.structs.replace(weights, version=weights.version + 1, tensors=bias)
    huge = msgspec.structs.replace(weights, version=weights.version + 1,
                                   spec=msgspec.structs.replace(weights.spec, input_dim=2**40))
    stop = Command(v=PROTOCOL_MAJOR, run_id=RUN, command="stop", issued_by="forger")
    pause = msgspec.structs.replace(stop, command="pause")
    done = MixingState(v=PROTOCOL_MAJOR, run_id=RUN, seq=2**40, global_samples=LONG_STEPS, target_samples=LONG_STEPS,
                       iteration=99, policy_version=99, p_partial=1.0, phase="done", paused=True, accepting=False)
    posing = Stats(v=PROTOCOL_MAJOR, run_id=RUN, role="learner", process_id="learner", host="x", pid=1, time=1.0,
                   policy_version=0, steps=0)
    forged = {name: (own, msgspec.msgpack.encode(dict(msgspec.msgpack.decode(payload), actor_id="actor-0")))
              for name, (key, payload) in forgeries(keys).items() if key != keys.report}
    forged["forged_actor_id"] = (own, encode(chunk(4, actor_id="actor-1", seq=10_000)))
    return {
        **forged,
        "weights_biased": (keys.weights, encode(forged_weights)),
        "weights_input_2_40": (keys.weights, encode(huge)),
        "weights_replayed": (keys.weights, encode(weights)),
        "report_2_64": (keys.report, encode(report(2**64 - 1))),
        "report_done_early": (keys.report, encode(report(100, done=True))),
        "mixing_done": (keys.mixing, encode(done)),
        "command_pause": (keys.command, encode(pause)),
        "command_stop": (keys.command, encode(stop)),
        "stats_posing_as_learner": (keys.stats("learner", "learner"), encode(posing)),
        "chunk_on_another_actors_key": (keys.chunk("actor-1"), encode(chunk(4, actor_id="actor-1", seq=5))),
    }


def test_a_compromised_actor_credential_changes_nothing_in_the_embedded_default(tmp_path: Path) -> None:
    """`pogrl train`'s own bus: every forgery sent with actor-0's credential is denied at the router or
    refused by meaning, a flood on every channel included, and the run ends exact, unstopped, unrestarted."""
    config_path = tmp_path / "run.yaml"
    config_path.write_text(yaml.safe_dump({"run_id": RUN, "task": "cartpole", "mask": "1,3", "steps": LONG_STEPS,
                                           "envs_per_actor": 2, "chunk_rows": CHUNK_ROWS,
                                           "ppo": {"batch_steps": 512, "minibatches": 4, "epochs": 1}}))
    clean_dir = tmp_path / "clean"  # the same run, untouched: one actor makes it reproducible from its seed
    subprocess.run(train_command("--config", str(config_path), "--actors", "1", "--run-dir", str(clean_dir)),
                   check=True, capture_output=True, timeout=240)
    clean = json.loads((clean_dir / "summary.json").read_text())
    run_dir = tmp_path / "run"
    launcher = subprocess.Popen(train_command("--config", str(config_path), "--actors", "1", "--run-dir",
                                              str(run_dir)), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    forger = None
    try:
        metrics = run_dir / "metrics.jsonl"
        wait_for(lambda: metrics.exists() and metrics.read_text().count("\n") >= 1, 120, "a first iteration",
                 launcher)
        config = load_config(run_dir / "config.yaml")
        endpoint = (run_dir / ENDPOINT_FILE).read_text().strip()
        security = config.bus.security.as_user("actor-0")
        forger = ZenohBus(BusSettings(mode="client", connect=[endpoint], security=security))
        keys = Keys(RUN)
        replies = forger.query(keys.weights, 5.0)  # an actor may fetch the weights: the replay's material
        assert replies
        weights = Decoder(PolicyWeights).decode(replies[0], RUN)
        sent = every_forgery(keys, weights)
        for key, payload in sent.values():
            forger.publish(key, payload, reliable=True)
        # the flood: every channel but actor-0's own chunk key, where a compromised actor can only lose its
        # own data (the per-key share and the actors' stall release keep the run going: the open-bus test)
        flood_on = [(key, payload) for key, payload in sent.values() if key != keys.chunk("actor-0")]
        deadline, flooded = time.monotonic() + FLOOD_S, 0
        while time.monotonic() < deadline:
            for key, payload in flood_on:
                forger.publish(key, payload)
                flooded += 1
        print(f"injected with actor-0's credential: {len(sent)} forgeries ({', '.join(sent)}), then {flooded} "
              f"more in a {FLOOD_S:.0f} s flood on {len({k for k, _ in flood_on})} channels")
        assert launcher.wait(timeout=240) == 0, launcher.stderr.read().decode()[-3000:]  # type: ignore[union-attr]
        summary = json.loads((run_dir / "summary.json").read_text())
        print(f"observed: {summary}")
        assert not summary.get("stopped")
        assert set(summary["restarts"].values()) == {0}
        assert LONG_STEPS <= summary["global_samples"] < LONG_STEPS + CHUNK_ROWS
        assert summary["return_last40"] <= 500
        assert summary["duplicates"] == 0
        same = ("global_samples", "iterations", "episodes", "return_last40", "policy_version")
        assert {k: summary[k] for k in same} == {k: clean[k] for k in same}  # no forgery had an effect
        dropped = summary["dropped"]
        for reason in ("action_range", "oversized", "episode", "spec", "key"):
            assert dropped.get(reason, 0) >= 1, reason  # own-key chunks reach the learner and are refused
    finally:
        if forger is not None:
            forger.close()
        interrupt(launcher)
