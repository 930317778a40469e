"""set_schedule over the bus: the scheduler takes it from the next iteration, records it, and broadcasts it;
the learner follows the broadcast."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

from pogrl.proto import PROTOCOL_MAJOR, Command, Keys, encode
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import build_config
from pogrl.services.roles.actor_service import ActorService
from pogrl.services.roles.learner_service import LearnerService
from pogrl.services.roles.scheduler_service import CONFIG_HISTORY_FILE, SchedulerService
from pogrl.services.runtime.launcher import Watch


def test_set_schedule_partial_mid_run(tmp_path: Path) -> None:
    config = build_config({"task": "cartpole", "obs": "guided", "n_mix": 10_000_000, "steps": 2560, "actors": 1,
                           "envs_per_actor": 2, "chunk_rows": 16, "mixing_interval_s": 0.05,
                           "ppo": {"batch_steps": 256, "minibatches": 2, "epochs": 1}})
    hub, stop = MemoryHub(), threading.Event()
    services = [SchedulerService(MemoryBus(hub), config, run_dir=tmp_path),  # the history is the scheduler's
                LearnerService(MemoryBus(hub), config, tmp_path), ActorService(MemoryBus(hub), config, "actor-0", 0)]
    threads = [threading.Thread(target=s.run, args=(stop,), daemon=True) for s in services]
    keys, control = Keys(config.run_id), MemoryBus(hub)
    watch = Watch(control, keys)
    for thread in threads:
        thread.start()
    try:
        deadline = time.monotonic() + 120
        while (watch.report is None or watch.report.iteration < 2) and time.monotonic() < deadline:
            watch.poll(0.1)
        asked_at = watch.report.iteration if watch.report else -1
        assert asked_at >= 2
        control.publish(keys.command, encode(Command(v=PROTOCOL_MAJOR, run_id=config.run_id, command="set_schedule",
                                                     args={"schedule": "partial"}, issued_by="test")))
        while not watch.done and time.monotonic() < deadline:
            watch.poll(0.1)
        assert watch.done
        assert watch.mixing is not None
        assert watch.mixing.p_partial == 1.0
    finally:
        stop.set()
        for thread in threads:
            thread.join(timeout=30)
        control.close()
    history = [json.loads(line) for line in (tmp_path / CONFIG_HISTORY_FILE).read_text().splitlines()]
    assert [(h["command"], h["args"], h["issued_by"]) for h in history] == [("set_schedule", {"schedule": "partial"},
                                                                            "test")]
    records = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    changed = history[0]["iteration"]
    before = [r for r in records if r["iteration"] <= changed]
    after = [r for r in records if r["iteration"] > changed + 1]  # a batch collected once the scheduler switched
    assert all(r["mix/p_partial"] < 0.01 for r in before)
    assert after
    assert all(r["mix/p_partial"] == 1.0 for r in after)
    assert all(r["mix/partial_fraction"] > 0.9 for r in after)
