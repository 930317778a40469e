"""What the API knows about a run, built from bus messages only. Pure logic: no threads, no bus.

Feed it samples (key, payload) and liveliness changes with the time they arrived; read a Snapshot.
Every payload is decoded and validated; a bad one is counted by reason, never raised.
"""

from __future__ import annotations

import time
from collections import Counter, deque
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

from pogrl.proto import Command, Decoder, Keys, LearnerMetrics, MixingState, ProtocolError, SampleReport, Stats
from pogrl.scheduler import make_schedule
from pogrl.scheduler.report_check import report_bounds
from pogrl.services.config.settings import RunConfig

VIEWS = ("full", "mixed", "partial")
LAG_STATS = ("mean", "max")
Channel = Literal["mixing", "report", "stats", "metrics", "command", "other"]


class Observer(Protocol):
    """Where observations that make histograms go (the Prometheus metrics); all optional."""

    def message(self, channel: str, size: int) -> None: ...

    def policy_lag(self, lag: int) -> None: ...

    def learner_record(self, record: dict[str, float | None]) -> None: ...


class NullObserver:
    def message(self, channel: str, size: int) -> None:
        pass

    def policy_lag(self, lag: int) -> None:
        pass

    def learner_record(self, record: dict[str, float | None]) -> None:
        pass


class Rate:
    """Per-second rate of a cumulative counter over a sliding time window."""

    def __init__(self, window_s: float) -> None:
        self.window_s = window_s
        self._points: deque[tuple[float, float]] = deque()

    def add(self, t: float, value: float) -> None:
        if self._points and value < self._points[-1][1]:
            self._points.clear()  # the counter restarted
        self._points.append((t, value))
        while len(self._points) > 2 and t - self._points[1][0] >= self.window_s:
            self._points.popleft()

    def per_second(self, now: float | None = None) -> float:
        if len(self._points) < 2:
            return 0.0
        (t0, v0), (t1, v1) = self._points[0], self._points[-1]
        if now is not None and now - t1 > self.window_s:
            return 0.0  # no news for a whole window: it stopped
        return (v1 - v0) / (t1 - t0) if t1 > t0 else 0.0


@dataclass
class ActorRecord:
    id: str
    host: str = ""
    pid: int = 0
    token: bool | None = None  # liveliness token state; None: never seen one
    last_seen: float | None = None  # arrival time of the last Stats
    policy_version: int = 0
    steps: int = 0
    restarts: int = 0
    rate: Rate = field(default_factory=lambda: Rate(10.0))


@dataclass
class ProcessRecord:
    role: str
    id: str
    host: str
    pid: int
    last_seen: float
    counters: dict[str, float]


@dataclass(frozen=True)
class ActorView:
    """One actor in the status (and the API's status response: the same class)."""

    id: str
    host: str
    pid: int
    alive: bool
    last_seen: float | None  # seconds since the epoch
    policy_version: int
    steps: int
    restarts: int
    policy_lag: int  # versions behind the learner
    steps_per_s: float
    credit_granted: int | None = None  # off-policy: samples this actor id may have stepped (its credit grant)
    credit_spent: int | None = None  # off-policy: of them, what the actor has stepped (its last Stats)


@dataclass(frozen=True)
class Snapshot:
    """The run's status. Its fields are the API's status response too (`schemas.StatusResponse` derives
    from this class): a field added here appears in both."""

    run_id: str
    task: str
    algo: str
    obs: str
    phase: str
    paused: bool
    global_samples: int
    target_samples: int
    iteration: int
    policy_version: int
    p_partial: float | None
    n_mix: int | None
    schedule: str
    env_steps_per_s: float
    samples_per_s: float
    updates_per_s: float
    episodes: int
    return_last40: float | None
    return_last40_by_view: dict[str, float | None]  # full, mixed, partial: episodes by the views acted on
    rejected: dict[str, int]
    dropped: dict[str, int]  # chunks the learner did not train on, by reason (policy_lag, not_accepting, ...)
    duplicates: int
    policy_lag: dict[str, float | None]  # mean and max versions behind of the samples the learner last accepted
    restarts: int  # actor restarts seen, all actors (each actor's own count is in `actors`)
    actors: list[ActorView]
    processes: dict[str, int]  # processes publishing Stats, by role
    messages: dict[str, int]  # bus messages this API has seen, by channel
    last_message: float | None
    time: float


class StatusAggregator:
    def __init__(self, config: RunConfig, *, actor_timeout_s: float = 5.0, history: int = 20_000,
                 timeline_interval_s: float = 1.0, rate_window_s: float = 10.0,
                 observer: Observer | None = None) -> None:
        self.config = config
        self.keys = Keys(config.run_id)
        self.actor_timeout_s = actor_timeout_s
        self.timeline_interval_s = timeline_interval_s
        self.rate_window_s = rate_window_s
        self.observer: Observer = observer or NullObserver()
        schedule = make_schedule(config.obs, config.steps, config.n_mix)
        self.schedule: str = "linear" if config.obs == "guided" else config.obs
        self.n_mix: int | None = getattr(schedule, "n_mix", None)
        self.mixing: MixingState | None = None
        self.report: SampleReport | None = None
        self.by_view: dict[str, float | None] = dict.fromkeys(VIEWS)
        self.sample_lag: dict[str, float | None] = dict.fromkeys(LAG_STATS)  # the last iteration's, from its record
        self.actors: dict[str, ActorRecord] = {}
        self.processes: dict[tuple[str, str], ProcessRecord] = {}
        self.records: deque[dict[str, Any]] = deque(maxlen=history)
        self.timeline: deque[dict[str, Any]] = deque(maxlen=history)
        self.commands: deque[dict[str, Any]] = deque(maxlen=100)
        self.rejections: Counter[str] = Counter()  # messages this API could not decode or did not believe
        self.bounds = report_bounds(config.steps, config.chunk_rows, config.actors, config.envs_per_actor)
        self.messages: Counter[str] = Counter()
        self.last_message: float | None = None
        self._samples_rate = Rate(rate_window_s)
        self._updates_rate = Rate(rate_window_s)
        self._last_point = float("-inf")
        self._decoders: dict[str, Decoder[Any]] = {
            "mixing": Decoder(MixingState), "report": Decoder(SampleReport), "stats": Decoder(Stats),
            "metrics": Decoder(LearnerMetrics), "command": Decoder(Command),
        }

    # -- input -----------------------------------------------------------------------------------

    def channel(self, key: str) -> Channel:
        if key == self.keys.mixing:
            return "mixing"
        if key == self.keys.report:
            return "report"
        if key == self.keys.command:
            return "command"
        if key == self.keys.learner_metrics:
            return "metrics"
        if key.startswith(f"{self.keys.prefix}/stats/"):
            return "stats"
        return "other"

    def on_sample(self, key: str, payload: bytes, now: float | None = None) -> None:
        now = time.time() if now is None else now
        channel = self.channel(key)
        self.messages[channel] += 1
        self.observer.message(channel, len(payload))
        if channel == "other":
            return
        try:
            message = self._decoders[channel].decode(payload, self.config.run_id)
            self._believe(key, message)
        except ProtocolError as error:
            self.rejections[error.reason] += 1
            return
        self.last_message = now
        if isinstance(message, MixingState):
            self._on_mixing(message, now)
        elif isinstance(message, SampleReport):
            self._on_report(message, now)
        elif isinstance(message, Stats):
            self._on_stats(message, now)
        elif isinstance(message, Command):
            self._on_command(message, now)
        else:
            self._on_metrics(message.iteration, message.time, message.record)

    def _believe(self, key: str, message: Any) -> None:
        """Raise ProtocolError for a decoded message no honest peer of this run sends: counters past what
        the learner can reach, or Stats under another process's key."""
        if isinstance(message, SampleReport):
            self.bounds.check(message)
        elif isinstance(message, MixingState):
            self.bounds.check_mixing(message)
        elif isinstance(message, Stats) and key != self.keys.stats(message.role, message.process_id):
            raise ProtocolError("key", f"stats of {message.role}/{message.process_id} on {key}")

    def on_alive(self, key: str, alive: bool) -> None:
        try:
            role, process_id = Keys.parse_alive(key)
        except ValueError:
            return
        if role == "actor":
            self._actor(process_id).token = alive

    def _actor(self, process_id: str) -> ActorRecord:
        if process_id not in self.actors:
            self.actors[process_id] = ActorRecord(process_id, rate=Rate(self.rate_window_s))
        return self.actors[process_id]

    def _on_mixing(self, mixing: MixingState, now: float) -> None:
        if self.mixing is not None and mixing.global_samples < self.mixing.global_samples:
            return  # reordered: the counter only moves forward
        self.mixing = mixing
        self._samples_rate.add(now, mixing.global_samples)
        self._updates_rate.add(now, mixing.iteration)
        if now - self._last_point >= self.timeline_interval_s:
            self._last_point = now
            self.timeline.append({
                "time": now, "global_samples": mixing.global_samples, "iteration": mixing.iteration,
                "p_partial": mixing.p_partial, "env_steps_per_s": self.env_steps_per_s(now),
                "samples_per_s": self._samples_rate.per_second(now),
                "updates_per_s": self._updates_rate.per_second(now),
            })

    def _on_report(self, report: SampleReport, now: float) -> None:
        if self.report is not None and report.accepted_samples < self.report.accepted_samples:
            return
        self.report = report
        if self.mixing is None:
            self._samples_rate.add(now, report.accepted_samples)
            self._updates_rate.add(now, report.iteration)

    def _on_stats(self, stats: Stats, now: float) -> None:
        self.processes[(stats.role, stats.process_id)] = ProcessRecord(
            stats.role, stats.process_id, stats.host, stats.pid, now, dict(stats.counters))
        if stats.role != "actor":
            return
        actor = self._actor(stats.process_id)
        if actor.pid and (actor.host, actor.pid) != (stats.host, stats.pid):
            actor.restarts += 1
            actor.rate = Rate(self.rate_window_s)
        actor.host, actor.pid, actor.last_seen = stats.host, stats.pid, now
        actor.policy_version, actor.steps = stats.policy_version, stats.steps
        actor.rate.add(now, stats.steps)
        self.observer.policy_lag(max(0, self.policy_version - stats.policy_version))

    def _on_command(self, command: Command, now: float) -> None:
        self.commands.append({"time": now, "command": command.command, "args": dict(command.args),
                              "issued_by": command.issued_by})
        if command.command == "set_schedule":
            schedule = command.args.get("schedule")
            if isinstance(schedule, str):
                self.schedule = schedule
                if schedule != "linear":
                    self.n_mix = None
            n_mix = command.args.get("n_mix")
            if isinstance(n_mix, int) and not isinstance(n_mix, bool) and n_mix >= 1:
                self.n_mix = n_mix

    def _on_metrics(self, iteration: int, t: float, record: dict[str, float | None]) -> None:
        if self.records and iteration <= self.records[-1]["iteration"]:
            return  # a duplicate or a replay
        self.records.append({**record, "iteration": iteration, "time": t})
        for view in VIEWS:
            if f"return_last40/{view}" in record:
                self.by_view[view] = record[f"return_last40/{view}"]
        for stat in LAG_STATS:
            if f"policy_lag/{stat}" in record:
                self.sample_lag[stat] = record[f"policy_lag/{stat}"]
        self.observer.learner_record(record)

    # -- output ----------------------------------------------------------------------------------

    @property
    def policy_version(self) -> int:
        if self.mixing is not None:
            return self.mixing.policy_version
        return self.report.policy_version if self.report is not None else 0

    def actor_alive(self, actor: ActorRecord, now: float) -> bool:
        if actor.token is not None:
            return actor.token
        return actor.last_seen is not None and now - actor.last_seen <= self.actor_timeout_s

    def env_steps_per_s(self, now: float) -> float:
        return sum(a.rate.per_second() for a in self.actors.values() if self.actor_alive(a, now))

    def metrics_since(self, since: int, limit: int) -> list[dict[str, Any]]:
        return [r for r in self.records if r["iteration"] > since][:limit]

    def timeline_since(self, since: float, limit: int) -> list[dict[str, Any]]:
        return [p for p in self.timeline if p["time"] > since][:limit]

    def _credit_spent(self, actor_id: str) -> int | None:
        process = self.processes.get(("actor", actor_id))
        spent = None if process is None else process.counters.get("credit/spent")
        return None if spent is None else int(spent)

    def snapshot(self, now: float | None = None) -> Snapshot:
        now = time.time() if now is None else now
        mixing, report, config = self.mixing, self.report, self.config
        rejected: Counter[str] = Counter(self.rejections)
        for process in self.processes.values():
            for name, value in process.counters.items():
                if name.startswith("rejected/"):
                    rejected[name.removeprefix("rejected/")] += int(value)
        credits = (mixing.credits if mixing is not None else None) or {}
        actors = [
            ActorView(a.id, a.host, a.pid, self.actor_alive(a, now), a.last_seen, a.policy_version, a.steps,
                      a.restarts, max(0, self.policy_version - a.policy_version), a.rate.per_second(now),
                      credits[a.id].granted if a.id in credits else None, self._credit_spent(a.id))
            for a in sorted(self.actors.values(), key=lambda a: a.id)
        ]
        processes: Counter[str] = Counter(p.role for p in self.processes.values())
        return Snapshot(
            run_id=config.run_id, task=config.task, algo=config.algo, obs=config.obs,
            phase=mixing.phase if mixing is not None else "unknown",
            paused=mixing.paused if mixing is not None else False,
            global_samples=mixing.global_samples if mixing else (report.accepted_samples if report else 0),
            target_samples=mixing.target_samples if mixing else config.steps,
            iteration=mixing.iteration if mixing else (report.iteration if report else 0),
            policy_version=self.policy_version,
            p_partial=mixing.p_partial if mixing is not None else None,
            n_mix=self.n_mix, schedule=self.schedule,
            env_steps_per_s=sum(a.steps_per_s for a in actors if a.alive),
            samples_per_s=self._samples_rate.per_second(now),
            updates_per_s=self._updates_rate.per_second(now),
            episodes=report.episodes if report else 0,
            return_last40=report.return_last40 if report else None,
            return_last40_by_view=dict(self.by_view),
            rejected=dict(rejected),
            dropped=dict(report.dropped) if report else {},
            duplicates=report.duplicates if report else 0,
            policy_lag=dict(self.sample_lag),
            restarts=sum(a.restarts for a in actors),
            actors=actors, processes=dict(processes), messages=dict(self.messages),
            last_message=self.last_message, time=now,
        )
