"""The simulated robot: the run's task with the robot's own options (perturbed dynamics), optionally in a
process of its own, as a real robot controller would be."""

from __future__ import annotations

import contextlib
import multiprocessing as mp
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from typing import Any

import gymnasium as gym
import numpy as np

from pogrl.actor.robot.config import RobotConfig
from pogrl.actor.robot.driver import RobotDriver, RobotStep
from pogrl.actor.robot.task_driver import TaskDriver

START_TIMEOUT_S = 60.0  # the child imports gymnasium and MuJoCo before it answers


@dataclass(frozen=True)
class SimRobotSpec:
    """Everything the robot process needs to build its task (plain, picklable values)."""

    task: str
    mask: str | None = None
    observation: Sequence[Mapping[str, Any]] | None = None
    task_options: Mapping[str, Any] = field(default_factory=dict)  # the run's options with the robot's on top
    control_hz: float = 50.0
    full_observation: bool = True

    def build(self) -> TaskDriver:
        from pogrl.actor.tasks import make_task

        task = make_task(self.task, self.mask, observation=self.observation, **dict(self.task_options))
        return TaskDriver(task, self.control_hz, self.full_observation)


def _serve(spec: SimRobotSpec, conn: Connection) -> None:
    """The robot process: answers reset/step/close requests until closed or its parent goes away."""
    try:
        driver = spec.build()
    except Exception as error:  # reported to the parent, which raises it
        conn.send(("error", repr(error)))
        return
    conn.send(("ready", (driver.observation_dim, driver.action_space)))
    try:
        while True:
            try:
                command, arg = conn.recv()
            except EOFError:
                return
            if command == "close":
                return
            conn.send(driver.reset(arg) if command == "reset" else driver.step(arg))
    finally:
        driver.close()
        conn.close()


class SubprocessDriver:
    """A driver whose robot runs in a child process; every call is one request over a pipe."""

    def __init__(self, spec: SimRobotSpec) -> None:
        self.control_hz = spec.control_hz
        context = mp.get_context("spawn")
        self._conn, child = context.Pipe()
        self.process = context.Process(target=_serve, args=(spec, child), name="pogrl-sim-robot", daemon=True)
        self.process.start()
        child.close()
        if not self._conn.poll(START_TIMEOUT_S):
            self.close()
            raise RuntimeError(f"the simulated robot did not start within {START_TIMEOUT_S} s")
        status, payload = self._conn.recv()
        if status != "ready":
            self.close()
            raise ValueError(f"the simulated robot failed to start: {payload}")
        self.observation_dim: int = payload[0]
        self.action_space: gym.spaces.Space = payload[1]

    def _call(self, command: str, arg: Any) -> RobotStep:
        self._conn.send((command, arg))
        result = self._conn.recv()
        assert isinstance(result, RobotStep)
        return result

    def reset(self, seed: int | None = None) -> RobotStep:
        return self._call("reset", seed)

    def step(self, action: np.ndarray) -> RobotStep:
        return self._call("step", np.asarray(action))

    def close(self) -> None:
        if self.process.is_alive():
            with contextlib.suppress(BrokenPipeError, OSError):
                self._conn.send(("close", None))
            self.process.join(10.0)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self._conn.close()


def sim_robot_spec(
    task: str, mask: str | None, observation: Sequence[Mapping[str, Any]] | None,
    run_task_options: Mapping[str, Any], robot: RobotConfig,
) -> SimRobotSpec:
    return SimRobotSpec(task, mask, observation, {**run_task_options, **robot.task_options}, robot.control_hz,
                        robot.full_observation)


def robot_driver(spec: SimRobotSpec, separate_process: bool = True) -> RobotDriver:
    """The simulated robot, in its own process or in this one."""
    return SubprocessDriver(spec) if separate_process else spec.build()
