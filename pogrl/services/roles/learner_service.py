"""The learner process shell: chunks in; weights, reports and run artefacts out."""

from __future__ import annotations

import logging
import math
import threading
import time
from collections import Counter
from pathlib import Path
from typing import Any

import gymnasium as gym
import msgspec
import numpy as np
import torch

from pogrl.actor.core import task_layout
from pogrl.actor.tasks import Task
from pogrl.core import Bus, Subscription
from pogrl.learner.artifacts import SUMMARY_FILE, write_json_atomic
from pogrl.learner.checkpoint import CHECKPOINT_FILE, REPLAY_FILE, load_checkpoint, save_checkpoint
from pogrl.learner.chunk_check import ChunkCheck
from pogrl.learner.core import LearnerCore
from pogrl.learner.episodes import Episode
from pogrl.learner.group import LearnerGroup
from pogrl.learner.loggers import RunLoggers
from pogrl.learner.off_policy import OffPolicyLearner
from pogrl.learner.on_policy import OnPolicyLearner
from pogrl.learner.registry import AgentContext
from pogrl.learner.sharding import GroupSchedule, shard_section, shard_steps
from pogrl.learner.views import View
from pogrl.policy.files import POLICY_FILE, save_policy
from pogrl.policy.history import HistoryLayout
from pogrl.policy.teacher import deployed_module
from pogrl.proto import (
    PROTOCOL_MAJOR,
    Command,
    Decoder,
    Keys,
    LearnerMetrics,
    MixingState,
    ProtocolError,
    ScheduleSpec,
    encode,
)
from pogrl.proto.assignment import actor_rank, learner_id
from pogrl.proto.codec import CONTROL_MAX_BYTES
from pogrl.proto.codec import chunk_decoder as chunk_decoder_for
from pogrl.scheduler import Schedule
from pogrl.scheduler.report_check import report_bounds
from pogrl.scheduler.schedules import schedule_from_spec, schedule_spec
from pogrl.services.config.settings import RunConfig
from pogrl.services.runtime.worker import RejectionLog, StatsPublisher

log = logging.getLogger("pogrl")
REPORT_INTERVAL_S = 0.1
CHUNK_INBOX = 8192  # chunks held between two drains, of all actors
INBOX_BYTES = 512 * 2**20  # and at most this much at the largest message (a bulk may be a megabyte)
CHUNKS_PER_ACTOR = 1024  # of one actor key: many rounds of its environments, and no more for a flood on one key
LIMIT_REPORT_GAP_S = 0.02  # off-policy: a moved pacing limit (updates ran) is reported at most this often

_VIEWS: dict[str, View] = {"full": "full", "partial": "partial", "guided": "acted"}


def action_bounds(space: gym.Space[Any]) -> tuple[np.ndarray, np.ndarray] | None:
    """A continuous action space's (low, high); None for discrete actions."""
    return (np.asarray(space.low), np.asarray(space.high)) if isinstance(space, gym.spaces.Box) else None


def build_agent(config: RunConfig, layout: HistoryLayout, task: Task, world: int = 1) -> Any:
    """The run's algorithm, built by its registry entry (for one rank of a group of `world`: its share)."""
    env = task.make_env()
    bounds = action_bounds(env.action_space)
    env.close()
    low, high = bounds if bounds is not None else (None, None)
    section = shard_section(config.algo_settings, config.algorithm.family, world)
    return config.algorithm.build(section, AgentContext(layout, low, high, config.seed, config.steps))


def build_chunk_check(config: RunConfig, layout: HistoryLayout, task: Task) -> ChunkCheck:
    """What the run's own actors can send: sizes from the task and the config, never from a peer."""
    env = task.make_env()
    space = env.action_space
    bounds = action_bounds(space) if config.off_policy else None
    time_limit = env.spec.max_episode_steps if env.spec is not None else getattr(env.unwrapped, "max_steps", None)
    env.close()
    return ChunkCheck(layout, config.chunk_rows, config.policy_history_length,
                      lstm_hidden=config.algorithm.lstm_hidden(config.algo_settings), action_bounds=bounds,
                      max_episode_steps=time_limit if isinstance(time_limit, int) else None,
                      envs=config.envs_per_actor)


def iteration_line(metrics: dict[str, Any], target: int) -> str:
    """One log line per learner iteration: what `docker logs` and `kubectl logs` show of progress."""
    def number(name: str, spec: str) -> str:
        value = metrics.get(name)
        return "-" if value is None else format(value, spec)

    return (f"iteration {metrics.get('iteration')}: {number('global_samples', 'd')}/{target} samples, "
            f"return_last40 {number('return_last40', '.2f')}, p_partial {number('mix/p_partial', '.3f')}, "
            f"update {number('time/update_s', '.2f')} s, wall {number('time/wall_s', '.0f')} s")


def chunk_sender(key: str) -> str:
    """The actor id a chunk key names (its last segment)."""
    return key.rsplit("/", 1)[-1]


def build_core(config: RunConfig, learner_id: str, layout: HistoryLayout, task: Task, world: int = 1) -> LearnerCore:
    """The learner core of a run config, by its algorithm's family: a rolling replay off-policy, batches on-policy;
    for one rank of a group of `world`, with its share of the budget and of each batch (pogrl.learner.group)."""
    agent = build_agent(config, layout, task, world)
    steps = shard_steps(config.steps, world)
    if config.off_policy:
        settings = shard_section(config.algo_settings, config.algorithm.family, world)
        return OffPolicyLearner(config.run_id, learner_id, layout, agent, steps, config.seed,
                                discount=task.discount, iteration_updates=settings.iteration_updates,
                                max_ahead_steps=settings.max_ahead_steps, max_policy_lag=config.policy_lag_limit)
    return OnPolicyLearner(config.run_id, learner_id, layout, agent, steps,
                           config.seed, discount=task.discount, view=_VIEWS[config.obs],
                           max_policy_lag=config.policy_lag_limit or 0,
                           relabel=config.obs == "guided" and config.guided_mode == "relabel",
                           step_rows=config.envs_per_actor)


class LearnerService:
    def __init__(
        self, bus: Bus, config: RunConfig, run_dir: Path | None, process_id: str = "learner", resume: bool = False,
        group: LearnerGroup | None = None,
    ) -> None:
        """`group`: this process is one rank of a data-parallel learner group (pogrl.learner.group); it reports
        as its rank's learner id, takes only its actors' chunks, and only rank 0 publishes and writes files."""
        torch.set_num_threads(config.torch_threads)
        self.bus = bus
        self.config = config
        self.group = group
        self.lead = group is None or group.lead
        self.run_dir = run_dir
        self.process_id = process_id if group is None else learner_id(group.rank)
        self._group_ledgers: list[dict[str, Any]] = []  # every rank's ledger at the group's last checkpoint
        self.keys = Keys(config.run_id)
        task = config.make_task()
        self.layout = task_layout(task, config.policy_history_length)
        self.schedule = config.make_schedule()  # the scheduler's initial one too: a MixingState changes it
        self._schedule_spec = schedule_spec(self.schedule)  # the wire form of the one in force
        self._pending_schedule: tuple[ScheduleSpec, Schedule] | None = None  # broadcast, due at its from_iteration
        self.mixing_bounds = report_bounds(config.steps, config.chunk_rows, config.actors, config.envs_per_actor)
        torch.manual_seed(config.seed)
        self.core = build_core(config, self.process_id, self.layout, task, 1 if group is None else group.world)
        self.chunk_check = build_chunk_check(config, self.layout, task)
        self.rejections = RejectionLog("learner")
        self.metrics = RunLoggers(run_dir, config.log) if run_dir and self.lead else None
        if resume:
            self._resume()
        if group is not None:
            self._join(group)
        self._weights = encode(self.core.weights())
        self._started = time.monotonic()
        self._firsts_from = (self.core.counters.accepted_samples, self.core.counters.iteration)
        self.first_sample_at: float | None = None  # time.time() of this start's first accepted sample
        self.first_update_at: float | None = None  # and of its first finished update
        self._last_checkpoint = (self.core.counters.iteration, time.monotonic())
        self._last_replay_checkpoint = self.core.counters.iteration
        self.finished = threading.Event()
        self.stop_requested = False  # a `stop` command ended the loop (not a signal or the parent's exit)
        self._reported_limit: int | None = None

    @property
    def checkpoint_path(self) -> Path | None:
        return self.run_dir / CHECKPOINT_FILE if self.run_dir else None

    @property
    def replay_path(self) -> Path | None:
        """Where SAC's replay is saved, when `replay_checkpoint_every` turns it on."""
        if self.run_dir is None or not self.config.replay_checkpoint_every or self.core.replay is None:
            return None
        return self.run_dir / REPLAY_FILE

    def _join(self, group: LearnerGroup) -> None:
        """Average gradients over the group at every step, from rank 0's weights (identical on every rank)."""
        algorithm = getattr(self.core, "algorithm", None)
        if not hasattr(algorithm, "grad_hook"):
            raise ValueError(f"{self.config.algo} has no gradient hook: it cannot run with learners > 1")
        algorithm.grad_hook = group.average_gradients  # type: ignore[union-attr]
        group.broadcast_state(algorithm)

    def _rank_state(self, state: dict[str, Any]) -> dict[str, Any]:
        """This rank's state in a checkpoint: rank 0's algorithm with this rank's own ledger."""
        ranks = state.get("group")
        world = 1 if self.group is None else self.group.world
        held = 1 if ranks is None else len(ranks)
        if held != world:
            raise ValueError(f"{self.checkpoint_path} was written by {held} learner(s); this run has learners {world}")
        return state if ranks is None or self.group is None else {**state, **ranks[self.group.rank]}

    def _resume(self) -> None:
        if self.checkpoint_path is None:
            raise ValueError("resuming needs a run directory")
        state = self._rank_state(load_checkpoint(self.checkpoint_path))
        self.core.load_state_dict(state)
        # a "schedule" in an older checkpoint is left unread: the scheduler holds it and the next MixingState says
        if self.metrics:
            self.metrics.truncate_after(self.core.counters.iteration, self.core.counters.accepted_samples)
        replay = self.replay_path
        if replay is not None and replay.exists() and self.core.replay is not None:
            self.core.replay.load_state_dict(load_checkpoint(replay))
            log.info("replay restored: %d transitions", len(self.core.replay))
        elif self.core.replay is not None:
            log.warning("no saved replay (replay_checkpoint_every is %d): SAC resumes with an empty replay, "
                        "which an uninterrupted run never has", self.config.replay_checkpoint_every)
        log.info("resumed at iteration %d, %d samples, policy version %d", self.core.counters.iteration,
                 self.core.counters.accepted_samples, self.core.counters.policy_version)

    def checkpoint(self, replay: bool = False) -> None:
        """The learner's state; then the replay if asked or due (`replay_checkpoint_every` iterations
        since the last). The replay is written right after the state of the same iteration, so a
        resumed learner never holds transitions its counters do not include. In a group, see
        `_group_checkpoint`."""
        if self.group is not None:
            self._group_checkpoint(self.group)
            return
        if self.checkpoint_path is None:
            return
        save_checkpoint(self.checkpoint_path, self.core.state_dict())
        iteration = self.core.counters.iteration
        self._last_checkpoint = (iteration, time.monotonic())
        path = self.replay_path
        due = iteration - self._last_replay_checkpoint >= self.config.replay_checkpoint_every
        if path is not None and self.core.replay is not None and (replay or due):
            save_checkpoint(path, self.core.replay.state_dict())
            self._last_replay_checkpoint = iteration

    def _group_checkpoint(self, group: LearnerGroup) -> None:
        """A collective: every rank's ledger goes to rank 0, which writes them with its own state (the
        replay is not saved: it refills on resume). Every rank calls it at the same points (start, every
        `checkpoint_every` iterations, finish), never by time or on a signal."""
        state = self.core.state_dict()
        self._group_ledgers = group.exchange({k: v for k, v in state.items() if k != "algorithm"})
        self._last_checkpoint = (self.core.counters.iteration, time.monotonic())
        if group.lead and self.checkpoint_path is not None:
            save_checkpoint(self.checkpoint_path, {**state, "group": self._group_ledgers})

    def _maybe_checkpoint(self) -> None:
        iteration, at = self._last_checkpoint
        due = self.core.counters.iteration - iteration >= self.config.checkpoint_every
        timed = self.group is None and time.monotonic() - at >= self.config.checkpoint_interval_s
        if due or timed:
            self.checkpoint()

    def run(self, stop: threading.Event) -> None:
        """Serve until `stop`; a crash from here on loses nothing the checkpoint at start or a later one has."""
        self.checkpoint()  # before anything is published: the next incarnation's epoch is above this one's
        wake = threading.Event()
        chunk_bytes = max(self.chunk_check.max_bytes, self.chunk_check.max_bulk_bytes)  # a chunk or a bulk
        held = max(64, min(CHUNK_INBOX, INBOX_BYTES // chunk_bytes))
        chunks = self.bus.subscribe(self.keys.all_chunks, wake=wake, maxsize=held,
                                    per_key=min(CHUNKS_PER_ACTOR, held), max_bytes=chunk_bytes)
        commands = self.bus.subscribe(self.keys.command, wake=wake, max_bytes=CONTROL_MAX_BYTES)
        mixing = self.bus.subscribe(self.keys.mixing, max_bytes=CONTROL_MAX_BYTES)  # the schedule; read each pass
        mixing_decoder = Decoder(MixingState, max_bytes=CONTROL_MAX_BYTES)
        chunk_decoder = chunk_decoder_for(chunk_bytes)  # TrajectoryChunk or (minor 8) TrajectoryBulk
        command_decoder = Decoder(Command, max_bytes=CONTROL_MAX_BYTES)
        stats = StatsPublisher(self.bus, self.keys, "learner", self.process_id, self.config.stats_interval_s)
        if self.lead:  # the group's face: its other ranks publish reports only
            self.bus.serve(self.keys.weights, lambda: self._weights)
            self.bus.token(self.keys.alive("learner", self.process_id))
            self.bus.publish(self.keys.weights, self._weights, reliable=True)
        self._report()
        last_report = time.monotonic()
        was_accepting = self.core.accepting
        while not stop.is_set():
            if not self.core.has_work:
                limit_pending = self.core.pacing_limit != self._reported_limit
                wake.wait(LIMIT_REPORT_GAP_S if limit_pending else REPORT_INTERVAL_S)
            wake.clear()
            before = self.core.counters.accepted_samples
            for sample in chunks.inbox.drain():
                if not self._takes(sample.key):
                    continue  # another rank's actor
                try:
                    chunk = chunk_decoder.decode(sample.payload, self.config.run_id)
                    self.chunk_check.check(chunk, chunk_sender(sample.key))
                except ProtocolError as error:
                    self.core.reject(error.reason)
                    self.rejections.add(error)
                    continue
                try:
                    self.core.ingest(chunk)  # counts its own drops (duplicate, policy_lag, not_accepting)
                except ProtocolError as error:
                    self.rejections.add(error)
                except Exception as error:  # a chunk the checks let through and the core cannot take: a bug,
                    # logged and counted, and the learner goes on with every other actor's data
                    self.core.reject("shape")
                    self.rejections.add(ProtocolError("shape", f"the learner could not take chunk "
                                                               f"{chunk.actor_id}/{chunk.seq}: {error!r}"))
            self.core.counters.dropped.update(self.rejections.take_drops(chunks.inbox, commands.inbox, mixing.inbox))
            self._stamp_firsts()
            for sample in commands.inbox.drain():
                try:
                    command = command_decoder.decode(sample.payload, self.config.run_id)
                except ProtocolError as error:
                    self.core.reject(error.reason)
                    self.rejections.add(error)
                    continue
                if command.command == "stop":
                    self.stop_requested = True
                    stop.set()
                elif command.command == "checkpoint" and self.group is None:  # a group's are collective
                    self.checkpoint(replay=True)
            self._take_mixing(mixing, mixing_decoder)
            accepting = self.core.accepting
            if accepting != was_accepting:
                self._report()  # pacing: tell the actors at once
                last_report = time.monotonic()
            if self.core.has_work:
                if self.core.pauses_to_update:
                    self._report()  # not accepting: actors stop while the batch trains
                self._work()
            was_accepting = self.core.accepting
            since = time.monotonic() - last_report
            limit_moved = self.core.pacing_limit != self._reported_limit and since >= LIMIT_REPORT_GAP_S  # credits
            if (self.core.counters.accepted_samples != before or accepting != was_accepting or limit_moved
                    or since > 1.0):
                self._report()
                last_report = time.monotonic()
            if self.core.done and not self.finished.is_set():
                self._finish()
            elif not self.finished.is_set():
                self._maybe_checkpoint()  # by time between iterations too
            self._stamp_firsts()
            if self.lead:
                stats.maybe_publish(self.core.counters.policy_version, self.core.counters.iteration,
                                    {f"dropped/{k}": float(v) for k, v in self.core.counters.dropped.items()})
        self.stop_requested |= self._stop_pending(commands, command_decoder)
        self._wind_up()
        if self.metrics:
            self.metrics.close()

    def _takes(self, key: str) -> bool:
        """Whether this learner takes the chunks on `key`: all of them, or in a group its rank's actors'."""
        return self.group is None or actor_rank(chunk_sender(key), self.group.world) == self.group.rank

    @property
    def rank_schedule(self) -> Schedule:
        """The schedule at this learner's own counts (a group's rank: scaled to the group's count)."""
        return self.schedule if self.group is None else GroupSchedule(self.schedule, self.group.world)

    def _take_mixing(self, mixing: Subscription, decoder: Decoder[MixingState]) -> None:
        """The scheduler's broadcasts, checked as actors check them. The newest one's schedule is pending until
        the iteration it applies from; when it is the schedule in force, nothing is pending."""
        for sample in mixing.inbox.drain():
            try:
                state = decoder.decode(sample.payload, self.config.run_id)
                self.mixing_bounds.check_mixing(state)
                spec = state.schedule
                schedule = None if spec is None else schedule_from_spec(spec)
            except ProtocolError as error:
                self.core.reject(error.reason)
                self.rejections.add(error)
                continue
            except ValueError as error:  # a decoded spec the schedule classes refuse
                self.core.reject("schema")
                self.rejections.add(ProtocolError("schema", f"mixing state schedule: {error}"))
                continue
            if spec is not None and schedule is not None:
                self._pending_schedule = None if spec == self._schedule_spec else (spec, schedule)
        self._adopt_due_schedule()

    def _adopt_due_schedule(self) -> None:
        """Take the pending schedule once this learner has reached the iteration it applies from."""
        pending = self._pending_schedule
        if pending is not None and self.core.counters.iteration >= pending[0].from_iteration:
            (self._schedule_spec, self.schedule), self._pending_schedule = pending, None
            log.info("schedule from iteration %d: %r", self.core.counters.iteration, self.schedule)

    def _report(self) -> None:
        report = msgspec.structs.replace(self.core.report(), epoch=self.core.epoch)
        self._reported_limit = report.sample_limit
        self.bus.publish(self.keys.report, encode(report), reliable=True)

    def _work(self) -> None:
        done = self.core.work(self.rank_schedule)
        if done is not None:
            self._publish_iteration(done)

    def _publish_iteration(self, metrics: dict[str, Any]) -> None:
        self._adopt_due_schedule()
        metrics["mix/p_partial"] = self.rank_schedule.p_partial(self.core.counters.accepted_samples)
        metrics["time/wall_s"] = time.monotonic() - self._started
        if not self.lead:
            self._maybe_checkpoint()
            return
        self._weights = encode(self.core.weights())
        started = time.perf_counter()
        self.bus.publish(self.keys.weights, self._weights, reliable=True)
        metrics["time/broadcast_s"] = time.perf_counter() - started
        metrics["weights_bytes"] = len(self._weights)
        if self.metrics:
            self.metrics.write(metrics)
        log.info("%s", iteration_line(metrics, self.core.target_samples))  # a group's rank 0: its own share
        record = {k: float(v) if v is not None and math.isfinite(v) else None for k, v in metrics.items()
                  if v is None or isinstance(v, int | float)}
        message = LearnerMetrics(v=PROTOCOL_MAJOR, run_id=self.config.run_id, learner_id=self.process_id,
                                 iteration=self.core.counters.iteration, time=time.time(), record=record)
        self.bus.publish(self.keys.learner_metrics, encode(message), reliable=True)
        self._maybe_checkpoint()

    @property
    def saved_samples(self) -> int:
        """The accepted count a checkpoint keeps: an on-policy batch in progress is not in it."""
        unsaved = self.core.unsaved_samples
        return self.core.counters.accepted_samples - unsaved

    def summary(self, stopped: bool = False) -> dict[str, Any]:
        """The run's summary; `stopped`: a run ended by a `stop` command, with the counts its checkpoint keeps."""
        counters, episodes = self.core.counters, self.core.episodes
        samples = self.saved_samples if stopped else counters.accepted_samples
        summary: dict[str, Any] = {
            "run_id": self.config.run_id,
            "task": self.config.task,
            "algo": self.config.algo,
            "obs": self.config.obs,
            "steps": self.config.steps,
            "global_samples": samples,
            "iterations": counters.iteration,
            "policy_version": counters.policy_version,
            "episodes": episodes.completed,
            "episodes_incomplete": episodes.incomplete,
            "return_last40": episodes.mean_return(),
            "p_partial_final": self.schedule.p_partial(samples),
            "dropped": dict(counters.dropped),
            "dropped_samples": dict(counters.dropped_samples),
            "duplicates": counters.duplicates,
            "waste_share": self.waste_share(stopped),
            "wall_s": time.monotonic() - self._started,
            "first_sample_at": self.first_sample_at,
            "first_update_at": self.first_update_at,
        }
        if self.core.reports_discounted:
            summary["discounted_return_last40"] = episodes.mean_discounted_return()
        if self.group is not None:
            summary.update(self._group_totals())
        if stopped:
            summary["stopped"] = True
        return summary

    def _group_totals(self) -> dict[str, Any]:
        """The summary's counts over every rank, from their ledgers at the group's last checkpoint (the finish
        writes one); the returns are the mean over every rank's window of recent episodes."""
        ledgers = self._group_ledgers
        counters = [ledger["counters"] for ledger in ledgers]
        samples = sum(int(c["accepted_samples"]) for c in counters)
        dropped, dropped_samples = Counter[str](), Counter[str]()
        for c in counters:
            dropped.update(c["dropped"])
            dropped_samples.update(c.get("dropped_samples", {}))
        window = [Episode(*e) for ledger in ledgers for e in ledger["episodes"]["window"]]
        wasted = dropped_samples["policy_lag"] + dropped_samples["not_accepting"]
        totals: dict[str, Any] = {
            "global_samples": samples,
            "learners": len(ledgers),
            "episodes": sum(int(ledger["episodes"]["completed"]) for ledger in ledgers),
            "episodes_incomplete": sum(int(ledger["episodes"].get("incomplete", 0)) for ledger in ledgers),
            "return_last40": float(np.mean([e.total for e in window])) if window else None,
            "p_partial_final": self.schedule.p_partial(samples),
            "dropped": dict(dropped),
            "dropped_samples": dict(dropped_samples),
            "duplicates": sum(int(c["duplicates"]) for c in counters),
            "waste_share": wasted / (samples + wasted) if samples + wasted else 0.0,
        }
        if self.core.reports_discounted:
            totals["discounted_return_last40"] = float(np.mean([e.discounted for e in window])) if window else None
        return totals

    def _stamp_firsts(self) -> None:
        """Note when this start first accepted a sample and first finished an update, as wall-clock time
        (time.time()): the launcher, on the same machine, subtracts its own start (time_to_first_*_s)."""
        samples, iteration = self._firsts_from
        if self.first_sample_at is None and self.core.counters.accepted_samples > samples:
            self.first_sample_at = time.time()
        if self.first_update_at is None and self.core.counters.iteration > iteration:
            self.first_update_at = time.time()

    def waste_share(self, stopped: bool = False) -> float:
        """Of the environment steps that reached this learner, the share never trained on: the new samples
        of chunks it dropped for `policy_lag` or `not_accepting` (and, `stopped`, those of the batch in
        progress), over those plus the samples it accepted. Rows an actor stepped but never sent are not
        seen here; with credit pacing an actor sends every row it stepped before it waits."""
        dropped = self.core.counters.dropped_samples
        wasted = dropped["policy_lag"] + dropped["not_accepting"] + (self.core.unsaved_samples if stopped else 0)
        taken = self.core.counters.accepted_samples + dropped["policy_lag"] + dropped["not_accepting"]
        return wasted / taken if taken else 0.0

    def _finish(self) -> None:
        self.checkpoint(replay=True)
        if self.run_dir and self.lead:
            self._save_policy()
            write_json_atomic(self.run_dir / SUMMARY_FILE, self.summary())
        self.finished.set()
        self._report()

    def _stop_pending(self, commands: Subscription, decoder: Decoder[Command]) -> bool:
        """Whether a `stop` command waits among those not taken yet (in one process, another service that
        took it first may have set the shared `stop`)."""
        for sample in commands.inbox.drain():
            try:
                if decoder.decode(sample.payload, self.config.run_id).command == "stop":
                    return True
            except ProtocolError:
                continue
        return False

    def _wind_up(self) -> None:
        """The loop ended before the run was finished (a `stop` command, SIGTERM, the launcher gone): a final
        checkpoint (with the replay, where it is saved) so that `--resume` goes on from here; after a `stop`
        command also the policy and a summary marked stopped."""
        if self.finished.is_set():
            return
        if self.group is None:  # a group's checkpoints are collective: it resumes from its last one
            self.checkpoint(replay=True)
        if self.stop_requested and self.run_dir and self.lead:
            self._save_policy()
            write_json_atomic(self.run_dir / SUMMARY_FILE, self.summary(stopped=True))
        log.info("%s at %d of %d samples, iteration %d: checkpoint written", "stopped" if self.stop_requested
                 else "interrupted", self.saved_samples, self.config.steps, self.core.counters.iteration)

    def _save_policy(self) -> None:
        assert self.run_dir is not None
        policy, _ = self.core.policy_module()
        save_policy(self.run_dir / POLICY_FILE, deployed_module(policy), self.layout, self.core.counters.policy_version)
