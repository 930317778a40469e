"""SIGKILL the scheduler of a live run (real processes, real Zenoh on loopback) and start another on
the same run directory: the global count and the mixing schedule go on where they were."""

from __future__ import annotations

import signal
import subprocess
from pathlib import Path

import pytest
import yaml

from pogrl.core import Subscription
from pogrl.proto import PROTOCOL_MAJOR, Command, Decoder, Keys, MixingState, encode
from pogrl.scheduler.persistence import SCHEDULER_STATE_FILE, load_state
from pogrl.services.bus.zenoh_bus import connect_when_ready
from pogrl.services.config.settings import BusSettings
from tests.integration.open_bus import free_port
from tests.integration.processes import pogrl_command, stop_all, wait_for

CONFIG_N_MIX = 200_000  # the config's schedule
COMMANDED_N_MIX = 20_000  # the schedule an operator switches to before the crash
BATCH = 512  # PPO batch; the one actor steps exactly one batch per version, so iteration i begins at i * BATCH


def per_batch(m: MixingState) -> float:
    """The commanded schedule's p_partial for the batch m's iteration collects (on-policy: one per batch)."""
    return m.iteration * BATCH / COMMANDED_N_MIX


def newest(subscription: Subscription, into: list[MixingState]) -> MixingState | None:
    for sample in subscription.inbox.drain():
        into.append(Decoder(MixingState).decode(sample.payload, "sched"))
    return into[-1] if into else None


def test_a_restarted_scheduler_continues_the_count_and_the_schedule(tmp_path: Path) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    config_path = tmp_path / "run.yaml"
    config_path.write_text(yaml.safe_dump({
        "run_id": "sched", "task": "cartpole", "mask": "1,3", "obs": "guided", "steps": 1_000_000,
        "n_mix": CONFIG_N_MIX, "actors": 1, "envs_per_actor": 4, "mixing_interval_s": 0.2,
        "ppo": {"batch_steps": BATCH, "minibatches": 4, "epochs": 1}}))
    run_dir = tmp_path / "run"
    common = ["--config", str(config_path), "--connect", endpoint]
    procs = {"router": subprocess.Popen(pogrl_command("router", "--listen", endpoint), stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL)}
    bus = connect_when_ready(BusSettings(mode="client", connect=[endpoint]), lambda: procs["router"].poll() is None)
    keys = Keys("sched")
    mixing = bus.subscribe(keys.mixing)
    seen: list[MixingState] = []

    def start(name: str, *args: str) -> None:
        procs[name] = subprocess.Popen(pogrl_command(*args, *common), stdout=subprocess.DEVNULL,
                                       stderr=subprocess.DEVNULL)

    try:
        start("scheduler", "scheduler", "--run-dir", str(run_dir))
        start("learner", "learner", "--run-dir", str(run_dir))
        start("actor", "actor", "--index", "0")
        wait_for(lambda: (m := newest(mixing, seen)) is not None and m.iteration >= 2, 120, "two iterations")
        bus.publish(keys.command, encode(Command(v=PROTOCOL_MAJOR, run_id="sched", command="set_schedule",
                                                 args={"n_mix": COMMANDED_N_MIX}, issued_by="test")), reliable=True)
        wait_for(lambda: (m := newest(mixing, seen)) is not None and m.global_samples > 0
                 and m.iteration > 0 and m.p_partial == pytest.approx(per_batch(m)), 120,
                 "the commanded schedule in force")
        procs["scheduler"].send_signal(signal.SIGKILL)
        procs["scheduler"].wait(timeout=30)
        wait_for(lambda: bus.alive(keys.all_alive("scheduler")) == [], 30, "the scheduler's token to go")
        saved = load_state(run_dir / SCHEDULER_STATE_FILE)
        assert saved is not None
        newest(mixing, seen)
        last_old = seen[-1]
        print(f"injected: SIGKILL to the scheduler at {last_old.global_samples} samples, iteration "
              f"{last_old.iteration}, p_partial {last_old.p_partial:.4f} (n_mix {COMMANDED_N_MIX} by command, "
              f"{CONFIG_N_MIX} in the config); its state file holds {saved['global_samples']} samples")

        seen.clear()
        start("scheduler", "scheduler", "--run-dir", str(run_dir), "--resume")
        wait_for(lambda: newest(mixing, seen) is not None, 60, "the new scheduler's first broadcast")
        first = seen[0]
        # the old one may die with its batch full (accepting=False): the next iteration then begins at that
        # same count, so wait until the actors have stepped past it too
        wait_for(lambda: (m := newest(mixing, seen)) is not None and m.iteration > last_old.iteration
                 and m.global_samples > last_old.global_samples, 120, "samples counted under the new scheduler")
        later = seen[-1]
        print(f"observed: first broadcast of the new scheduler at {first.global_samples} samples, p_partial "
              f"{first.p_partial:.4f}; later {later.global_samples} samples, iteration {later.iteration}, "
              f"p_partial {later.p_partial:.4f}")
        # the file lags the broadcasts by a fraction of a second; a restored scheduler says "waiting" (actors
        # do not step) until the learner's next report brings the exact count
        assert first.global_samples >= saved["global_samples"] > 0  # not from zero
        assert saved["schedule"] == {"kind": "LinearSchedule", "n_mix": COMMANDED_N_MIX}
        off_schedule = [(m.iteration, m.global_samples, m.phase, m.p_partial) for m in seen
                        if m.p_partial != pytest.approx(per_batch(m))]
        assert off_schedule == []  # not the config's
        training = [m for m in seen if m.phase == "training"]
        assert training[0].global_samples >= last_old.global_samples  # actors act on a count that went on
        assert all(m.phase == "waiting" for m in seen[: seen.index(training[0])])
        counts = [m.global_samples for m in seen]
        assert counts == sorted(counts)  # never back
        assert later.global_samples > last_old.global_samples
        assert all(p.poll() is None for p in procs.values())  # nothing else crashed
    finally:
        bus.close()
        stop_all(list(procs.values()))
