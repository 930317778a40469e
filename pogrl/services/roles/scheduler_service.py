"""The scheduler process shell: reports and commands in, MixingState out."""

from __future__ import annotations

import json
import logging
import threading
import time
from pathlib import Path
from typing import Any

from pogrl.core import Bus, Subscription
from pogrl.proto import Command, Decoder, Keys, ProtocolError, SampleReport, encode
from pogrl.proto.codec import CONTROL_MAX_BYTES
from pogrl.scheduler import SchedulerCore
from pogrl.scheduler.persistence import SCHEDULER_STATE_FILE, load_state, save_state
from pogrl.scheduler.report_check import report_bounds
from pogrl.services.config.settings import RunConfig
from pogrl.services.runtime.worker import RejectionLog, StatsPublisher

log = logging.getLogger("pogrl")
SAVE_INTERVAL_S = 0.2  # counters alone are rewritten at most this often (commands and schedule switches at once)
ON_POLICY_CREDIT_SLICES = 4  # on-policy, an actor holds a quarter of its share of the batch at a time (CreditBook)
_OPERATOR_STATE = ("paused", "schedule", "schedule_from", "pending")  # saved at once when changed (credits too)
CONFIG_HISTORY_FILE = "config_history.jsonl"  # in the run directory: one line per schedule change


def _grants(state: dict[str, Any]) -> dict[str, int]:
    """Each actor id's cumulative grant in a state dict (none in files written before credit pacing)."""
    return {actor: line[0] for actor, line in state.get("credits", {}).get("accounts", {}).items()}


class Membership:
    """Actors' liveliness changes, taken on Zenoh's thread and handed to the service's own."""

    def __init__(self, wake: threading.Event) -> None:
        self._events: list[tuple[str, bool]] = []
        self._lock, self._wake = threading.Lock(), wake

    def on_change(self, key: str, alive: bool) -> None:
        with self._lock:
            self._events.append((key, alive))
        self._wake.set()

    def drain(self) -> list[tuple[str, bool]]:
        with self._lock:
            events, self._events = self._events, []
        return events


class SchedulerService:
    """With a run directory, the scheduler keeps its state in SCHEDULER_STATE_FILE there; with
    `resume`, it starts from that file (a restarted scheduler, or `pogrl train --resume`)."""

    def __init__(self, bus: Bus, config: RunConfig, process_id: str = "scheduler", run_dir: Path | None = None,
                 resume: bool = False) -> None:
        self.bus = bus
        self.config = config
        self.process_id = process_id
        self.keys = Keys(config.run_id)
        self.core = SchedulerCore(config.run_id, config.steps, config.make_schedule(),
                                  credit_quantum=config.envs_per_actor, per_iteration=not config.off_policy,
                                  credit_slices=1 if config.off_policy else ON_POLICY_CREDIT_SLICES,
                                  learners=config.learners)
        ahead = config.algo_settings.max_ahead_steps if config.off_policy else None
        if ahead is not None and ahead < 2 * config.actors * config.envs_per_actor:
            log.warning("%s.max_ahead_steps %d is less than two steps of credit per actor (%d actors of %d "
                        "environments): actors will often wait for credit", config.algorithm.section, ahead,
                        config.actors, config.envs_per_actor)
        self.rejections = RejectionLog("scheduler")
        self.report_bounds = report_bounds(config.steps, config.chunk_rows, config.actors, config.envs_per_actor,
                                           config.learners)
        self.run_dir = run_dir
        self.state_path = run_dir / SCHEDULER_STATE_FILE if run_dir else None
        self._reports = Decoder(SampleReport, max_bytes=CONTROL_MAX_BYTES)
        self._commands = Decoder(Command, max_bytes=CONTROL_MAX_BYTES)
        self._saved: dict[str, Any] | None = None
        self._saved_at = float("-inf")
        if resume:
            self._restore()

    def _restore(self) -> None:
        state = load_state(self.state_path) if self.state_path else None
        if state is None:
            log.warning("no scheduler state to resume from at %s; the counter comes from the learner's next report",
                        self.state_path)
            return
        self.core.load_state_dict(state)
        self._saved = state
        log.info("scheduler resumed at %d samples, iteration %d, p_partial %.4f", self.core.state.global_samples,
                 self.core.state.iteration, self.core.p_partial())

    def save(self, force: bool = False) -> None:
        """Write the state file when it changed: at once for a pause or a schedule, at most every
        SAVE_INTERVAL_S for the counters alone (unless forced). What a crash loses of the counters, the
        learner's next report brings back; what an operator asked for is never lost, and neither is a
        credit grant (`run` saves before it broadcasts one)."""
        if self.state_path is None:
            return
        state, saved = self.core.state_dict(), self._saved or {}
        urgent = any(state[k] != saved.get(k) for k in _OPERATOR_STATE) or _grants(state) != _grants(saved)
        if not force and not urgent:
            if time.monotonic() - self._saved_at < SAVE_INTERVAL_S:
                return
            if all(state[k] == saved.get(k) for k in state if k != "seq"):
                return
        save_state(self.state_path, state)
        self._saved = state
        self._saved_at = time.monotonic()

    def run(self, stop: threading.Event) -> None:
        wake = threading.Event()
        reports = self.bus.subscribe(self.keys.report, wake=wake, max_bytes=CONTROL_MAX_BYTES)
        commands = self.bus.subscribe(self.keys.command, wake=wake, max_bytes=CONTROL_MAX_BYTES)
        stats = StatsPublisher(self.bus, self.keys, "scheduler", self.process_id, self.config.stats_interval_s)
        self.bus.token(self.keys.alive("scheduler", self.process_id))
        membership = Membership(wake)
        watch = self.bus.watch_alive(self.keys.all_alive("actor"), membership.on_change)
        last_broadcast = 0.0
        try:
            while not stop.is_set():
                wake.wait(self.config.mixing_interval_s)
                wake.clear()
                changed = self._take_membership(membership)
                self.rejections.take_drops(reports.inbox, commands.inbox)
                changed |= self._take_reports(reports)
                changed |= self._take_commands(commands, stop)
                changed |= self.core.tick()
                now = time.monotonic()
                if changed or now - last_broadcast >= self.config.mixing_interval_s:
                    message = self.core.mixing_state()
                    self.save()
                    self.bus.publish(self.keys.mixing, encode(message))
                    last_broadcast = now
                stats.maybe_publish(self.core.state.policy_version, self.core.state.global_samples,
                                    self._counters())
        finally:
            watch.close()
            self.save(force=True)

    def _counters(self) -> dict[str, float]:
        counters = {f"rejected/{k}": float(v) for k, v in self.rejections.counts.items()}
        book = self.core.credits
        if book.active:
            counters.update({"credit/window": float(book.window), "credit/outstanding": float(book.outstanding)})
        return counters

    def _take_membership(self, membership: Membership) -> bool:
        changed = False
        for key, alive in membership.drain():
            try:
                _, actor_id = Keys.parse_alive(key)
            except ValueError:
                continue
            changed |= self.core.set_actor_alive(actor_id, alive)
        return changed

    def _take_reports(self, reports: Subscription) -> bool:
        changed = False
        for sample in reports.inbox.drain():
            try:
                report = self._reports.decode(sample.payload, self.config.run_id)
                self.report_bounds.check(report)
                changed |= self.core.on_report(report)
            except ProtocolError as error:
                self.rejections.add(error)
        return changed

    def _take_commands(self, commands: Subscription, stop: threading.Event) -> bool:
        changed = False
        for sample in commands.inbox.drain():
            try:
                command = self._commands.decode(sample.payload, self.config.run_id)
            except ProtocolError as error:
                self.rejections.add(error)
                continue
            if command.command in ("pause", "resume"):
                changed |= self.core.set_paused(command.command == "pause")
            elif command.command == "stop":
                stop.set()
            elif command.command == "set_schedule":
                changed |= self._reschedule(command)
            self.save(force=True)  # an operator's pause or schedule is never lost to a restart
        return changed

    def _reschedule(self, command: Command) -> bool:
        """A schedule change, taken from the learner's next iteration on (every broadcast carries it) and
        recorded in the run's config history; True when it was taken."""
        try:
            schedule = self.config.rescheduled(command.args)
            self.core.set_schedule(schedule)
        except ValueError as error:
            self.rejections.add(ProtocolError("schema", str(error)))
            return False
        if self.run_dir:
            record = {"time": time.time(), "iteration": self.core.state.iteration, "command": "set_schedule",
                      "args": dict(command.args), "issued_by": command.issued_by, "schedule": repr(schedule)}
            try:
                with (self.run_dir / CONFIG_HISTORY_FILE).open("a") as handle:
                    handle.write(json.dumps(record, sort_keys=True) + "\n")
            except OSError as error:  # the change is taken and saved in the state file all the same
                log.warning("could not record the schedule change in %s: %s", CONFIG_HISTORY_FILE, error)
        return True
