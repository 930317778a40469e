"""The scheduler process shell: reports and commands in, MixingState out."""

from __future__ import annotations

import threading
import time

from pogrl.proto import Command, Decoder, Keys, ProtocolError, SampleReport, encode
from pogrl.scheduler import SchedulerCore
from pogrl.services.bus import Bus
from pogrl.services.settings import RunConfig
from pogrl.services.worker import RejectionLog, StatsPublisher


class SchedulerService:
    def __init__(self, bus: Bus, config: RunConfig, process_id: str = "scheduler") -> None:
        self.bus = bus
        self.config = config
        self.process_id = process_id
        self.keys = Keys(config.run_id)
        self.core = SchedulerCore(config.run_id, config.steps, config.make_schedule())
        self.rejections = RejectionLog("scheduler")

    def run(self, stop: threading.Event) -> None:
        wake = threading.Event()
        reports = self.bus.subscribe(self.keys.report, wake=wake)
        commands = self.bus.subscribe(self.keys.command, wake=wake)
        report_decoder, command_decoder = Decoder(SampleReport), Decoder(Command)
        stats = StatsPublisher(self.bus, self.keys, "scheduler", self.process_id, self.config.stats_interval_s)
        self.bus.token(self.keys.alive("scheduler", self.process_id))
        interval = self.config.mixing_interval_s
        last_broadcast = 0.0
        while not stop.is_set():
            wake.wait(interval)
            wake.clear()
            changed = False
            for sample in reports.inbox.drain():
                try:
                    changed |= self.core.on_report(report_decoder.decode(sample.payload, self.config.run_id))
                except ProtocolError as error:
                    self.rejections.add(error)
            for sample in commands.inbox.drain():
                try:
                    command = command_decoder.decode(sample.payload, self.config.run_id)
                except ProtocolError as error:
                    self.rejections.add(error)
                    continue
                if command.command in ("pause", "resume"):
                    changed |= self.core.set_paused(command.command == "pause")
                elif command.command == "stop":
                    stop.set()
                elif command.command == "set_schedule":
                    try:
                        self.core.set_schedule(self.config.rescheduled(command.args))
                    except ValueError as error:
                        self.rejections.add(ProtocolError("schema", str(error)))
            now = time.monotonic()
            if changed or now - last_broadcast >= interval:
                self.bus.publish(self.keys.mixing, encode(self.core.mixing_state()))
                last_broadcast = now
            stats.maybe_publish(self.core.state.policy_version, self.core.state.global_samples,
                                {f"rejected/{k}": float(v) for k, v in self.rejections.counts.items()})
