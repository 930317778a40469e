"""`pogrl train`: the whole run on this machine, as processes over Zenoh, or in one process."""

from __future__ import annotations

import json
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pogrl.actor.core import task_layout
from pogrl.learner.artifacts import SUMMARY_FILE, write_json_atomic
from pogrl.learner.checkpoint import CHECKPOINT_FILE
from pogrl.proto import PROTOCOL_MAJOR, Command, Decoder, Keys, MixingState, ProtocolError, SampleReport, encode
from pogrl.services.actor_service import ActorService
from pogrl.services.bus import Bus, MemoryBus, MemoryHub
from pogrl.services.learner_service import LearnerService
from pogrl.services.processes import ProcessGroup
from pogrl.services.progress import Progress
from pogrl.services.scheduler_service import SchedulerService
from pogrl.services.settings import BusSettings, RunConfig, dump_config, load_config
from pogrl.services.supervisor import ActorSupervisor, ServiceSupervisor
from pogrl.services.zenoh_bus import connect_when_ready

CONFIG_FILE = "config.yaml"
ENDPOINT_FILE = "router_endpoint"  # the run's router, for processes that attach later (pogrl robot)
POLL_S = 0.2


class RunFailedError(RuntimeError):
    """A service died, or the run did not finish."""


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@dataclass
class Watch:
    """What the launcher listens to: the newest MixingState and SampleReport."""

    bus: Bus
    keys: Keys

    def __post_init__(self) -> None:
        self.wake = threading.Event()
        self._mixing = self.bus.subscribe(self.keys.mixing, wake=self.wake)
        self._reports = self.bus.subscribe(self.keys.report, wake=self.wake)
        self.mixing: MixingState | None = None
        self.report: SampleReport | None = None

    def poll(self, timeout: float) -> None:
        self.wake.wait(timeout)
        self.wake.clear()
        for sample in self._mixing.inbox.drain():
            try:
                self.mixing = Decoder(MixingState).decode(sample.payload, self.keys.run_id)
            except ProtocolError:
                continue
        for sample in self._reports.inbox.drain():
            try:
                self.report = Decoder(SampleReport).decode(sample.payload, self.keys.run_id)
            except ProtocolError:
                continue

    @property
    def done(self) -> bool:
        return self.report is not None and self.report.done


def check_task(config: RunConfig) -> None:
    """Fail before starting anything if the task and its observation model do not fit together."""
    try:
        task = config.make_task()
        layout = task_layout(task, config.policy_history_length)
        if config.off_policy and layout.discrete:
            raise ValueError(f"{config.algo} supports continuous actions only; this task's are discrete")
    except (ValueError, TypeError) as error:
        raise RunFailedError(f"task {config.task!r}: {error}") from error


def resume_config(run_dir: Path, steps: int | None = None, actors: int | None = None) -> RunConfig:
    """The config a run was started with, with a larger budget or another actor count if asked."""
    path = run_dir / CONFIG_FILE
    if not (run_dir / CHECKPOINT_FILE).exists():
        raise RunFailedError(f"{run_dir} has no {CHECKPOINT_FILE} to resume from")
    return load_config(path, steps=steps, actors=actors)


def prepare_run_dir(config: RunConfig, run_dir: Path) -> Path:
    run_dir.mkdir(parents=True, exist_ok=True)
    path = run_dir / CONFIG_FILE
    dump_config(config, path)
    return path


def send_stop(bus: Bus, keys: Keys) -> None:
    command = Command(v=PROTOCOL_MAJOR, run_id=keys.run_id, command="stop", issued_by="launcher")
    bus.publish(keys.command, encode(command), reliable=True)


def finish_summary(run_dir: Path, wall_s: float) -> dict[str, Any]:
    path = run_dir / SUMMARY_FILE
    if not path.exists():
        raise RunFailedError(f"the learner wrote no {path}")
    summary: dict[str, Any] = json.loads(path.read_text())
    summary["learner_wall_s"] = summary.get("wall_s")
    summary["wall_s"] = wall_s
    write_json_atomic(path, summary)
    return summary


def train_processes(
    config: RunConfig, run_dir: Path, progress: bool = True, resume: bool = False, api_port: int | None = None
) -> dict[str, Any]:
    """Router, scheduler, learner, K actors and (with api_port) the API, as processes on 127.0.0.1."""
    started = time.monotonic()
    check_task(config)
    config_path = prepare_run_dir(config, run_dir)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    (run_dir / ENDPOINT_FILE).write_text(endpoint + "\n")
    group = ProcessGroup(run_dir / "logs")
    common = ["--config", str(config_path), "--connect", endpoint]
    keys = Keys(config.run_id)
    bar = Progress(config.steps, progress)
    try:
        router = group.start("router", ["router", "--listen", endpoint])
        bus = connect_when_ready(BusSettings(mode="client", connect=[endpoint]), lambda: router.process.poll() is None)
        try:
            watch = Watch(bus, keys)
            resuming = ["--resume"] if resume else []
            scheduler = ServiceSupervisor(  # a restarted scheduler goes on from its state file
                group, "scheduler", lambda restart: ["scheduler", *common, "--run-dir", str(run_dir),
                                                     *(["--resume"] if restart or resume else [])])
            scheduler.start()
            if api_port is not None:
                group.start("api", ["api", *common, "--api-port", str(api_port)])
            group.start("learner", ["learner", *common, "--run-dir", str(run_dir), *resuming])
            actors = ActorSupervisor(
                group, lambda i, restart: ["actor", *common, "--index", str(i), "--restart", str(restart)],
                config.actors)
            actors.start()
            while not watch.done:
                watch.poll(POLL_S)
                bar.update(watch.mixing, watch.report)
                dead = [c.name for c in group.exited() if c.name in ("router", "learner")]
                if dead:
                    raise RunFailedError(f"{', '.join(dead)} exited early; see {group.log_dir}")
                scheduler.poll()
                if scheduler.down:
                    raise RunFailedError(f"the scheduler crashed past its restart budget; see {group.log_dir}")
                actors.poll()
                if actors.all_down:
                    raise RunFailedError(f"every actor crashed past its restart budget; see {group.log_dir}")
            bar.update(watch.mixing, watch.report)
            send_stop(bus, keys)
        finally:
            bus.close()
    finally:
        bar.close()
        group.stop_all()
    return finish_summary(run_dir, time.monotonic() - started)


def train_in_process(
    config: RunConfig, run_dir: Path, progress: bool = False, resume: bool = False, api_port: int | None = None
) -> dict[str, Any]:
    """The same services on threads over an in-memory bus (tests, debugging)."""
    started = time.monotonic()
    check_task(config)
    prepare_run_dir(config, run_dir)
    hub = MemoryHub()
    stop = threading.Event()
    buses: list[MemoryBus] = []

    def bus() -> MemoryBus:
        buses.append(MemoryBus(hub))
        return buses[-1]

    services: list[Any] = [SchedulerService(bus(), config, run_dir=run_dir, resume=resume),
                           LearnerService(bus(), config, run_dir, resume=resume)]
    services += [ActorService(bus(), config, f"actor-{i}", i) for i in range(config.actors)]
    errors: list[BaseException] = []

    def run(service: Any) -> None:
        try:
            service.run(stop)
        except BaseException as error:
            errors.append(error)
            stop.set()

    threads = [threading.Thread(target=run, args=(s,), name=type(s).__name__, daemon=True) for s in services]
    watch = Watch(bus(), Keys(config.run_id))
    bar = Progress(config.steps, progress)
    api = None
    if api_port is not None:
        from pogrl.services.api.server import ApiService

        api = ApiService(bus(), config, config.api.model_copy(update={"port": api_port}))
        api.start()
    for thread in threads:
        thread.start()
    try:
        while not watch.done and not stop.is_set():
            watch.poll(POLL_S)
            bar.update(watch.mixing, watch.report)
    finally:
        stop.set()
        bar.close()
        if api is not None:
            api.stop()
        for thread in threads:
            thread.join()
        for b in buses:
            b.close()
    if errors:
        raise RunFailedError(f"a service failed: {errors[0]!r}") from errors[0]
    return finish_summary(run_dir, time.monotonic() - started)
