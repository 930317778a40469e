"""`pogrl train`: the whole run on this machine, as processes over Zenoh, or in one process."""

from __future__ import annotations

import json
import socket
import sys
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from pogrl.core import Bus, Service
from pogrl.learner.artifacts import CHECKPOINT_FILE, REPLAY_FILE, SUMMARY_FILE, write_json_atomic
from pogrl.proto import PROTOCOL_MAJOR, Command, Decoder, Keys, MixingState, ProtocolError, SampleReport, encode
from pogrl.proto.assignment import learner_id, learner_rank
from pogrl.scheduler.report_check import ReportBounds, report_bounds
from pogrl.services.bus.credentials import write_embedded_secrets
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.bus.security import CONTROL_USER
from pogrl.services.bus.zenoh_bus import connect_when_ready
from pogrl.services.config.settings import ConfigError, RunConfig, dump_config, load_config
from pogrl.services.roles.scheduler_service import SchedulerService
from pogrl.services.runtime.learner_group import LearnerGroupSupervisor, is_rank_name
from pogrl.services.runtime.processes import ProcessGroup
from pogrl.services.runtime.progress import Progress
from pogrl.services.runtime.supervisor import ActorSupervisor, RoleDownError, RunRoles, ServiceSupervisor
from pogrl.services.runtime.topology import Placement, service_args
from pogrl.services.runtime.warm import warm_context

CONFIG_FILE = "config.yaml"
ENDPOINT_FILE = "router_endpoint"  # the run's router, for processes that attach later (pogrl robot)
POLL_S = 0.2
STOP_GRACE_S = 60.0  # after a `stop` command: how long the learner may take to write its checkpoint and exit


class RunFailedError(RuntimeError):
    """A service died, or the run did not finish."""


class RunInputError(RunFailedError, ConfigError):
    """The run cannot start as asked (its task, its run directory); nothing was started. One line (exit 2)."""


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@dataclass
class Watch:
    """What the launcher listens to: the newest MixingState and SampleReport, and whether a `stop` came."""

    bus: Bus
    keys: Keys
    bounds: ReportBounds | None = None  # what the run's learner can report; None: take every report
    learners: int = 1  # a learner group: done once each of its ranks has reported done

    def __post_init__(self) -> None:
        self.wake = threading.Event()
        self._mixing = self.bus.subscribe(self.keys.mixing, wake=self.wake)
        self._reports = self.bus.subscribe(self.keys.report, wake=self.wake)
        self._commands = self.bus.subscribe(self.keys.command, wake=self.wake)
        self.mixing: MixingState | None = None
        self.report: SampleReport | None = None
        self.rank_done: dict[str, bool] = {}  # a group's rank learner ids -> their latest report's done
        self.stop_requested = False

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
                report = Decoder(SampleReport).decode(sample.payload, self.keys.run_id)
                if self.bounds is not None:
                    self.bounds.check(report)  # a forged "done" must not end the run
            except ProtocolError:
                continue
            self.report = report
            if learner_rank(report.learner_id) is not None:
                self.rank_done[report.learner_id] = report.done
        for sample in self._commands.inbox.drain():
            try:
                command = Decoder(Command).decode(sample.payload, self.keys.run_id)
            except ProtocolError:
                continue
            self.stop_requested |= command.command == "stop"

    @property
    def done(self) -> bool:
        if self.learners > 1:
            return all(self.rank_done.get(learner_id(r), False) for r in range(self.learners))
        return self.report is not None and self.report.done


def run_bounds(config: RunConfig) -> ReportBounds:
    return report_bounds(config.steps, config.chunk_rows, config.actors, config.envs_per_actor, config.learners)


def check_task(config: RunConfig) -> None:
    """Fail before starting anything if the task and its observation model do not fit together (or the
    task does not exist: gymnasium raises its own errors for an unknown id)."""
    from gymnasium.error import Error as GymError

    from pogrl.actor.core import task_layout

    try:
        task = config.make_task()
        layout = task_layout(task, config.policy_history_length)
        violations = config.algorithm.violations(config.facts(discrete=layout.discrete))
        if violations:
            raise ValueError("; ".join(violations))
    except (ValueError, TypeError, GymError) as error:
        cause = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise RunInputError(f"task {config.task!r}: {cause}") from error


def resume_config(run_dir: Path, steps: int | None = None, actors: int | None = None) -> RunConfig:
    """The config a run was started with, with a larger budget or another actor count if asked; RunInputError
    (one line naming the file) when its checkpoint, config or scheduler state cannot be resumed from as asked."""
    from pogrl.services.runtime.resume_check import check_resume

    if not (run_dir / CHECKPOINT_FILE).exists():
        raise RunInputError(f"{run_dir} has no {CHECKPOINT_FILE} to resume from")
    try:
        config = load_config(run_dir / CONFIG_FILE, steps=steps, actors=actors)
        check_task(config)
        check_resume(run_dir, config, steps)
    except ValueError as error:
        raise RunInputError(str(error)) from error
    return config


def prepare_run_dir(config: RunConfig, run_dir: Path) -> Path:
    run_dir.mkdir(parents=True, exist_ok=True)
    path = run_dir / CONFIG_FILE
    dump_config(config, path)
    return path


def send_stop(bus: Bus, keys: Keys) -> None:
    command = Command(v=PROTOCOL_MAJOR, run_id=keys.run_id, command="stop", issued_by="launcher")
    bus.publish(keys.command, encode(command), reliable=True)


def finish_summary(run_dir: Path, wall_s: float, restarts: dict[str, int] | None = None,
                   started_at: float | None = None) -> dict[str, Any]:
    """The learner's summary, finished (`"stopped": true` when a `stop` command ended the run early) or
    stopped, with the launcher's wall time, the restarts of each role and, given the launcher's start
    (`started_at`, time.time()), the time to the learner's first accepted sample and first finished update."""
    path = run_dir / SUMMARY_FILE
    if not path.exists():
        raise RunFailedError(f"the learner wrote no {path}")
    summary: dict[str, Any] = json.loads(path.read_text())
    summary["learner_wall_s"] = summary.get("wall_s")
    summary["wall_s"] = wall_s
    if started_at is not None:
        summary.update(times_to_first(summary, started_at))
    if restarts is not None:
        summary["restarts"] = restarts
    write_json_atomic(path, summary)
    return summary


def times_to_first(summary: dict[str, Any], started_at: float) -> dict[str, float | None]:
    """Seconds from the launcher's start to the learner's first sample and first update (None: none came).
    Both ends are wall-clock time.time() of processes on one machine, so they share a clock."""
    def since(at: Any) -> float | None:
        return None if at is None else max(0.0, float(at) - started_at)

    return {"time_to_first_sample_s": since(summary.get("first_sample_at")),
            "time_to_first_update_s": since(summary.get("first_update_at"))}


def resume_hint(run_dir: Path) -> str:
    return f"continue it with: pogrl train --resume {run_dir}"


def tell_if_stopped(summary: dict[str, Any], run_dir: Path) -> None:
    if summary.get("stopped"):
        print(f"run stopped at {summary['global_samples']} of {summary['steps']} samples; {resume_hint(run_dir)}",
              file=sys.stderr)


def clear_checkpoints(run_dir: Path) -> None:
    """A fresh run's learner must never resume from a checkpoint an earlier run left in its directory."""
    for name in (CHECKPOINT_FILE, REPLAY_FILE):
        (run_dir / name).unlink(missing_ok=True)


def role_command(role: str, placement: Placement, restart: int, index: int | None = None) -> list[str]:
    """A local role's command line (topology.service_args), for its `restart`-th start: a restarted scheduler
    goes on from its state file, a restarted learner from its last checkpoint (written at its start, so there
    is one unless it died before that: then it starts afresh), and an actor is told its restart count."""
    if restart and role == "scheduler":
        placement = replace(placement, resume=True)
    if restart and role == "learner" and not placement.resume:
        placement = replace(placement, restart_in_place=True)
    args = list(service_args(role, placement, index))
    return [*args, "--restart", str(restart)] if role == "actor" else args


def learner_supervisor(group: ProcessGroup, placement: Placement, learners: int) -> ServiceSupervisor:
    """The learner role: one process, or a group of `learners` ranks on a TCP store at 127.0.0.1 and a free port
    picked at each (re)start, restarted together (pogrl.services.runtime.learner_group)."""
    def one(restart: int) -> list[str]:
        return role_command("learner", placement, restart)

    if learners == 1:
        return ServiceSupervisor(group, "learner", one, warm=True)

    def rank(r: int, restart: int, port: int) -> list[str]:
        return [*one(restart), "--rank", str(r), "--world-size", str(learners), "--group-port", str(port)]

    return LearnerGroupSupervisor(group, "learner", one, warm=True, world=learners, rank_args=rank, port=free_port)


def summary_stamp(run_dir: Path) -> int | None:
    """When the summary file was last written (ns), None when there is none."""
    try:
        return (run_dir / SUMMARY_FILE).stat().st_mtime_ns
    except FileNotFoundError:
        return None


def stopped_since(run_dir: Path, stamp: int | None) -> bool:
    """Whether a learner wrote a stopped summary after `stamp` (so in this launch, not an earlier one)."""
    if summary_stamp(run_dir) == stamp:
        return False
    try:
        return bool(json.loads((run_dir / SUMMARY_FILE).read_text()).get("stopped"))
    except (OSError, ValueError):
        return False


def supervise(watch: Watch, roles: RunRoles, bar: Progress, stopped: Callable[[], bool]) -> bool:
    """Keep the roles running until the run is done (False) or a `stop` command ended it (True): the
    learner then writes its checkpoint and a stopped summary and exits, as the other roles do; nothing
    is restarted. `stopped()`: the learner's own word, should the command not reach this watch first."""
    while not watch.done:
        watch.poll(POLL_S)
        bar.update(watch.mixing, watch.report)
        if watch.stop_requested or (roles.learner.exited and stopped()):
            roles.learner.wait(STOP_GRACE_S)
            return True
        roles.poll()
    bar.update(watch.mixing, watch.report)
    return False


def train_processes(
    config: RunConfig, run_dir: Path, progress: bool = True, resume: bool = False, api_port: int | None = None,
    started_at: float | None = None,
) -> dict[str, Any]:
    """Router, scheduler, learner, K actors and (with api_port) the API, as processes on 127.0.0.1.

    Every role is spawned right after the router, without waiting for it: their imports (torch: seconds each)
    overlap the router's start, and each role's session retries until the router listens (role.open_bus).
    `started_at` (time.time()): when the command began, the origin of the summary's time_to_first_* (default:
    this call)."""
    started, started_at = time.monotonic(), time.time() if started_at is None else started_at
    warm = warm_context(config.algorithm.preload) if config.warm_start else None  # its imports overlap what follows
    check_task(config)
    credentials = write_embedded_secrets(run_dir, config, api_port)  # fresh: each role its own bus user
    config = credentials.secured(config)
    config_path = prepare_run_dir(config, run_dir)
    if not resume:
        clear_checkpoints(run_dir)
    stamp = summary_stamp(run_dir)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    (run_dir / ENDPOINT_FILE).write_text(endpoint + "\n")
    def child_env(name: str) -> Mapping[str, str]:  # every rank of a learner group is the learner user
        return credentials.child_env("learner" if is_rank_name(name) else name)

    group = ProcessGroup(run_dir / "logs", child_env=child_env, warm=warm)
    placement = Placement(config=str(config_path), connect=endpoint, listen=endpoint, run_dir=str(run_dir),
                          api_port=api_port or 0, router_config=True, resume=resume, scheduler_state=True)
    keys = Keys(config.run_id)
    bar = Progress(config.steps, progress)
    try:
        router = ServiceSupervisor(group, "router", lambda restart: role_command("router", placement, restart))
        router.start()
        bar.note(f"starting the router on {endpoint}, the scheduler, the learner and {config.actors} actor(s)")
        scheduler = ServiceSupervisor(group, "scheduler", lambda restart: role_command("scheduler", placement, restart))
        scheduler.start()
        api = None  # before the learner, so that it hears the first iteration's metrics
        if api_port is not None:
            api = ServiceSupervisor(group, "api", lambda restart: role_command("api", placement, restart))
            api.start()
        learner = learner_supervisor(group, placement, config.learners)
        learner.start()
        actors = ActorSupervisor(group, lambda i, restart: role_command("actor", placement, restart, i),
                                 config.actors, warm=True)
        actors.start()
        roles = RunRoles(router, scheduler, learner, actors, api)
        bus = connect_when_ready(credentials.client(endpoint, CONTROL_USER), lambda: router.running)
        bar.note("router up")
        try:
            watch = Watch(bus, keys, run_bounds(config), config.learners)
            stopped = supervise(watch, roles, bar, lambda: stopped_since(run_dir, stamp))
            if not stopped:
                send_stop(bus, keys)
        finally:
            bus.close()
    except RoleDownError as error:  # the learner saves its checkpoint on the SIGTERM stop_all sends
        raise RunFailedError(f"{error}; see {group.log_dir}; {resume_hint(run_dir)}") from error
    finally:
        bar.close()
        group.stop_all()
    if stopped and not stopped_since(run_dir, stamp):
        raise RunFailedError(f"stopped while the learner was down, so it wrote no summary; {resume_hint(run_dir)}")
    summary = finish_summary(run_dir, time.monotonic() - started, roles.restarts(), started_at)
    tell_if_stopped(summary, run_dir)
    return summary


def train_in_process(
    config: RunConfig, run_dir: Path, progress: bool = False, resume: bool = False, api_port: int | None = None,
    started_at: float | None = None,
) -> dict[str, Any]:
    """The same services on threads over an in-memory bus (tests, debugging)."""
    from pogrl.services.roles.actor_service import ActorService
    from pogrl.services.roles.learner_service import LearnerService

    started, started_at = time.monotonic(), time.time() if started_at is None else started_at
    if config.learners > 1:
        raise RunInputError(f"learners {config.learners} needs processes (a torch.distributed group); "
                            "drop --in-process or use learners: 1")
    check_task(config)
    prepare_run_dir(config, run_dir)
    hub = MemoryHub()
    stop = threading.Event()
    buses: list[MemoryBus] = []

    def bus() -> MemoryBus:
        buses.append(MemoryBus(hub))
        return buses[-1]

    services: list[Service] = [SchedulerService(bus(), config, run_dir=run_dir, resume=resume),
                               LearnerService(bus(), config, run_dir, resume=resume)]
    services += [ActorService(bus(), config, f"actor-{i}", i) for i in range(config.actors)]
    errors: list[BaseException] = []

    def run(service: Service) -> None:
        try:
            service.run(stop)
        except BaseException as error:
            errors.append(error)
            stop.set()

    threads = [threading.Thread(target=run, args=(s,), name=type(s).__name__, daemon=True) for s in services]
    watch = Watch(bus(), Keys(config.run_id), run_bounds(config))
    bar = Progress(config.steps, progress)
    api = None
    if api_port is not None:
        from pogrl.services.roles.api.server import ApiService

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
    summary = finish_summary(run_dir, time.monotonic() - started, started_at=started_at)
    tell_if_stopped(summary, run_dir)
    return summary
