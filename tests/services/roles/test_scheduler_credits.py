"""SchedulerService in an off-policy run (memory bus): credits split over the actors' liveliness tokens,
a dead actor's credit reassigned, grants saved before they are broadcast and restored by a restart,
and a hostile report rejected and counted."""

from __future__ import annotations

from pathlib import Path

import msgpack

from pogrl.proto import Keys, MixingState, encode
from pogrl.scheduler.persistence import SCHEDULER_STATE_FILE, load_state
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import build_config
from tests.integration.processes import wait_for
from tests.scheduler.test_core import report
from tests.services.roles.test_scheduler_state import Running, _mixing

CONFIG = build_config({"task": "gym:Pendulum-v1", "algo": "sac", "obs": "full", "steps": 10_000, "actors": 3,
                       "envs_per_actor": 2, "mixing_interval_s": 0.05})
RUN = CONFIG.run_id


def _granted(state: MixingState) -> dict[str, int]:
    return {actor: line.granted for actor, line in (state.credits or {}).items()}


def test_credits_follow_membership_survive_a_restart_and_bad_reports_are_counted(tmp_path: Path) -> None:
    hub, keys = MemoryHub(), Keys(RUN)
    control = MemoryBus(hub)
    seen: list[MixingState] = []
    mixing = control.subscribe(keys.mixing)
    tokens = {f"actor-{i}": control.token(keys.alive("actor", f"actor-{i}")) for i in range(3)}
    first = Running(hub, CONFIG, tmp_path, resume=False)
    try:
        control.publish(keys.report, encode(report(0, sample_limit=100)))
        wait_for(lambda: _mixing(mixing, seen) and sum(_granted(seen[-1]).values()) == 100, 10,
                 "the window of 100 split over three actors")
        split = _granted(seen[-1])
        saved = load_state(tmp_path / SCHEDULER_STATE_FILE)
        assert saved is not None
        assert {a: line[0] for a, line in saved["credits"]["accounts"].items()} == split  # saved before sent
        tokens.pop("actor-2").close()
        wait_for(lambda: _mixing(mixing, seen) and set(_granted(seen[-1])) == {"actor-0", "actor-1"}
                 and sum(_granted(seen[-1]).values()) == 100, 10, "actor-2's credit reassigned")
        after_death = _granted(seen[-1])
        print(f"observed: grants of three live actors {split}; after actor-2's token went {after_death}")
        assert split == {"actor-0": 34, "actor-1": 34, "actor-2": 32}
        assert after_death == {"actor-0": 50, "actor-1": 50}
        bad = msgpack.unpackb(encode(report(10, sample_limit=100)))
        bad["actors"] = {"actor-0": {"accepted": 11, "seen_below": 1}}  # more than the 10 accepted in all
        control.publish(keys.report, msgpack.packb(bad))
        wait_for(lambda: first.service.rejections.counts.get("schema") == 1, 10, "the bad report counted")
    finally:
        first.close()

    seen.clear()
    mixing.inbox.drain()  # the first scheduler's last broadcasts
    second = Running(hub, CONFIG, tmp_path, resume=True)
    try:
        wait_for(lambda: _mixing(mixing, seen), 10, "the restarted scheduler's first broadcast")
        assert seen[0].credits is None  # waiting for the learner
        control.publish(keys.report, encode(report(0, sample_limit=100)))
        wait_for(lambda: _mixing(mixing, seen) and seen[-1].credits is not None, 10, "credits again")
        print(f"observed: after the restart {_granted(seen[-1])}")
        assert _granted(seen[-1]) == after_death
    finally:
        second.close()
        for token in tokens.values():
            token.close()
        control.close()
