"""The robot actor as the run's only actor (in-memory bus): it trains the learner, paced at its control
rate, and reports its timing in its Stats."""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from pogrl.actor.robot.config import RobotConfig
from pogrl.actor.robot.sim import robot_driver, sim_robot_spec
from pogrl.proto import Decoder, Keys, Stats
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import RunConfig, build_config
from pogrl.services.roles.learner_service import LearnerService
from pogrl.services.roles.robot_service import RobotService
from pogrl.services.roles.scheduler_service import SchedulerService

TINY_COPOS = {"batch_steps": 100, "hidden": [16, 16], "vf_iters": 1}


class Run:
    """Scheduler, learner and robot on threads over one in-memory hub."""

    def __init__(self, config: RunConfig, robot: RobotConfig, run_dir: Path) -> None:
        self.hub = MemoryHub()
        self.buses: list[MemoryBus] = []
        self.stop = threading.Event()
        self.errors: list[BaseException] = []
        self.learner = LearnerService(self.bus(), config, run_dir)
        self.driver = robot_driver(sim_robot_spec(config.task, config.mask, config.observation, config.task_options,
                                                  robot), robot.separate_process)
        self.robot = RobotService(self.bus(), config, robot, self.driver)
        self.stats = self.bus().subscribe(Keys(config.run_id).all_stats)
        services: list[Any] = [SchedulerService(self.bus(), config), self.learner, self.robot]
        self.threads = [threading.Thread(target=self._run, args=(s,), daemon=True) for s in services]

    def bus(self) -> MemoryBus:
        self.buses.append(MemoryBus(self.hub))
        return self.buses[-1]

    def _run(self, service: Any) -> None:
        try:
            service.run(self.stop)
        except BaseException as error:
            self.errors.append(error)
            self.stop.set()

    def __enter__(self) -> Run:
        for thread in self.threads:
            thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop.set()
        for thread in self.threads:
            thread.join(30)
        for bus in self.buses:
            bus.close()
        self.driver.close()


@pytest.fixture
def config() -> RunConfig:
    return build_config({"run_id": "robot-run", "task": "ball-in-cup", "algo": "copos", "obs": "guided",
                         "steps": 300, "n_mix": 150, "actors": 0, "chunk_rows": 50, "copos": TINY_COPOS,
                         "task_options": {"max_steps": 50}, "mixing_interval_s": 0.05, "stats_interval_s": 0.1})


def robot_stats(run: Run) -> Iterator[Stats]:
    for sample in run.stats.inbox.drain():
        message = Decoder(Stats).decode(sample.payload, "robot-run")
        if message.process_id == "robot-0":
            yield message


def test_the_robot_alone_trains_the_run_at_its_control_rate(config: RunConfig, tmp_path: Path) -> None:
    robot = RobotConfig(task_options={"string_length": 0.4, "ball_mass": 0.04, "action_delay": 1},
                        control_hz=400.0, separate_process=True)
    started = time.monotonic()
    with Run(config, robot, tmp_path) as run:
        assert run.learner.finished.wait(120), "the run did not finish on the robot's samples"
        assert not run.errors
    wall = time.monotonic() - started
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["global_samples"] >= 300
    assert summary["iterations"] >= 3
    assert summary["episodes"] >= 5  # 50-step episodes: every sample came from the robot
    timing = run.robot.summary()
    assert timing["env_steps"] >= 300
    assert timing["robot/periods"] == timing["env_steps"]
    assert wall >= timing["env_steps"] / 400.0  # paced: no faster than the control rate
    assert 0 <= timing["robot/missed_deadlines"] <= timing["robot/periods"]
    counters = [dict(s.counters) for s in robot_stats(run)]
    assert counters
    assert "robot/missed_deadlines" in counters[-1]
    assert counters[-1]["robot/periods"] > 0


def test_a_robot_that_cannot_keep_up_reports_missed_deadlines(config: RunConfig, tmp_path: Path) -> None:
    robot = RobotConfig(control_hz=1e6, separate_process=False)  # a 1 us period: every step is late
    with Run(config.model_copy(update={"steps": 100, "n_mix": 50}), robot, tmp_path) as run:
        assert run.learner.finished.wait(120)
    timing = run.robot.summary()
    assert timing["robot/missed_deadlines"] >= 0.9 * timing["robot/periods"] > 0
    assert timing["robot/worst_overrun_ms"] > 0
