"""The simulated robot: the ball-in-cup task with the robot's own options, in a process of its own."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from pogrl.actor.robot.config import RobotConfig, load_robot_config
from pogrl.actor.robot.sim import SimRobotSpec, SubprocessDriver, robot_driver, sim_robot_spec
from pogrl.actor.robot.task_driver import TaskDriver
from pogrl.actor.tasks.ball_in_cup.env import BALL_POS, BALL_VEL


def test_the_robot_process_steps_the_same_simulation_as_this_process() -> None:
    spec = SimRobotSpec("ball-in-cup", task_options={"string_length": 0.45, "action_delay": 1}, control_hz=100.0)
    local = spec.build()
    remote = robot_driver(spec, separate_process=True)
    try:
        assert isinstance(remote, SubprocessDriver)
        assert remote.process.pid != os.getpid()
        assert remote.process.is_alive()
        assert (remote.observation_dim, remote.control_hz) == (15, 100.0)
        first, first_local = remote.reset(seed=4), local.reset(seed=4)
        assert first.full is not None
        np.testing.assert_array_equal(first.full, first_local.full)
        rng = np.random.default_rng(0)
        for _ in range(20):
            action = rng.uniform(-1, 1, 3).astype(np.float32)
            step, step_local = remote.step(action), local.step(action)
            np.testing.assert_array_equal(step.partial, step_local.partial)
            assert step.reward == step_local.reward
        np.testing.assert_array_equal(step.partial[BALL_VEL], 0.0)  # the partial view, made on the robot side
    finally:
        remote.close()
        local.close()
    assert not remote.process.is_alive()


def test_robot_options_override_the_runs_task_options() -> None:
    robot = RobotConfig(task_options={"string_length": 0.5, "ball_mass": 0.04}, control_hz=20.0,
                        full_observation=False)
    spec = sim_robot_spec("ball-in-cup", None, None, {"string_length": 0.3, "max_steps": 50}, robot)
    assert dict(spec.task_options) == {"string_length": 0.5, "ball_mass": 0.04, "max_steps": 50}
    driver = spec.build()
    try:
        first = driver.reset(seed=0)
        assert first.full is None  # a robot that measures the partial view only
        cup_underside = driver.env.unwrapped.data.site_xpos[driver.env.unwrapped._anchor]  # type: ignore[attr-defined]
        assert cup_underside[2] - first.partial[BALL_POS][2] == pytest.approx(0.5, abs=0.03)
        assert driver.control_hz == 20.0
    finally:
        driver.close()


def test_a_robot_that_cannot_start_says_why() -> None:
    with pytest.raises(ValueError, match=r"failed to start.*string_length"):
        SubprocessDriver(SimRobotSpec("ball-in-cup", task_options={"string_length": -1}))


def test_robot_config_files_are_validated(tmp_path: Path) -> None:
    path = tmp_path / "robot.yaml"
    path.write_text("control_hz: 0\n")
    with pytest.raises(ValueError, match="control_hz"):
        load_robot_config(path)
    path.write_text("task_options: {action_delay: 2}\nactor_id: wam-1\n")
    config = load_robot_config(path)
    assert (config.actor_id, config.task_options) == ("wam-1", {"action_delay": 2})


def test_task_driver_reports_success_from_the_task() -> None:
    driver = SimRobotSpec("ball-in-cup").build()
    assert isinstance(driver, TaskDriver)
    driver.reset(seed=0)
    env = driver.env.unwrapped
    env.place_ball(env.data.site_xpos[env._cup] + np.array([0.0, 0.0, 0.15]))  # type: ignore[attr-defined]
    steps = [driver.step(np.zeros(3, np.float32)) for _ in range(10)]  # it falls into the cup
    done = [s for s in steps if s.done]
    assert done
    assert done[0].success
    assert done[0].terminated
    driver.close()
