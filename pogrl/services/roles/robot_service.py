"""The robot actor's process shell: an actor whose one environment is a robot, driven at a fixed rate.

It speaks to the run as any actor does (liveliness `alive/actor/<id>`, chunks on `chunk/<id>`,
MixingState, weights, commands) and adds control-loop timing to its Stats counters (`robot/...`).
While it may not act (no weights of the current version, paused, the learner updating) the robot is
not stepped: a real robot's driver holds its pose meanwhile.
"""

from __future__ import annotations

import logging
import threading
from typing import Any

import torch

from pogrl.actor.core import task_layout
from pogrl.actor.robot.config import RobotConfig
from pogrl.actor.robot.core import RobotActorCore
from pogrl.actor.robot.driver import RobotDriver
from pogrl.actor.robot.pacer import Clock, Pacer
from pogrl.core import Bus
from pogrl.proto import Keys
from pogrl.services.config.settings import RunConfig
from pogrl.services.roles.acting_link import ActingLink
from pogrl.services.roles.actor_service import actor_seed, incarnation_base
from pogrl.services.runtime.worker import StatsPublisher

log = logging.getLogger("pogrl")
IDLE_WAIT_S = 0.2
ROBOT_INDEX = 900  # seeds robots apart from the run's simulated actors


class RobotService:
    def __init__(self, bus: Bus, config: RunConfig, robot: RobotConfig, driver: RobotDriver,
                 clock: Clock | None = None) -> None:
        torch.set_num_threads(config.torch_threads)
        self.bus, self.config, self.robot = bus, config, robot
        self.keys = Keys(config.run_id)
        self.seed = actor_seed(config.seed, ROBOT_INDEX, robot.seed)
        layout = task_layout(config.make_task(), config.policy_history_length)
        self.core = RobotActorCore(driver, layout, config.run_id, robot.actor_id, config.chunk_rows, self.seed,
                                   id_base=incarnation_base())
        self.pacer = Pacer(driver.control_hz, clock)
        self.link = ActingLink(bus, config, robot.actor_id, self.seed, f"robot {robot.actor_id}")

    def counters(self) -> dict[str, float]:
        counters = self.pacer.timing.counters(self.pacer.period_s)
        counters["robot/episodes"] = float(self.core.episodes_done)
        counters.update(self.link.rejection_counters())
        counters.update(self.link.credit_counters(self.core.env_steps))
        return counters

    def summary(self) -> dict[str, Any]:
        return {"actor_id": self.robot.actor_id, "control_hz": 1.0 / self.pacer.period_s,
                "env_steps": self.core.env_steps, **self.counters()}

    def run(self, stop: threading.Event) -> None:
        wake = threading.Event()
        link = self.link
        actor_id = self.robot.actor_id
        stats = StatsPublisher(self.bus, self.keys, "actor", actor_id, self.config.stats_interval_s)
        link.open(wake)
        missed_reported = 0
        try:
            while not stop.is_set() and link.poll(stop):
                if not link.can_act(self.core.env_steps):
                    link.send(self.core.flush())
                    wake.wait(IDLE_WAIT_S)
                    wake.clear()
                    self.pacer.restart()
                    continue
                assert link.policy is not None
                p_partial = link.p_partial
                if self.core.needs_reset:
                    self.core.begin_episode(p_partial)
                    self.pacer.restart()
                link.send(self.core.step(link.policy, p_partial))
                stats.maybe_publish(link.policy.version, self.core.env_steps, self.counters())
                self.pacer.tick()
                missed = self.pacer.timing.missed
                if missed > missed_reported and (missed_reported == 0 or missed >= 2 * missed_reported):
                    log.warning("robot %s missed %d of %d control deadlines (worst overrun %.1f ms)", actor_id,
                                missed, self.pacer.timing.periods, 1e3 * self.pacer.timing.worst_overrun_s)
                    missed_reported = missed
        finally:
            if link.policy is not None:
                stats.maybe_publish(link.policy.version, self.core.env_steps, self.counters(), force=True)
            self.core.close()
