"""Each masked index is the named physical quantity of the -v5 model (read from data by name)."""

from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pytest

import pogrl.actor.tasks  # noqa: F401  (registers pogrl/*)
from pogrl.actor.tasks import make_task
from pogrl.actor.tasks.mujoco import MASKED_MUJOCO, PENDULUM_READINGS

Quantities = Callable[[object], list[float]]


def qpos(env: object, joint: str) -> float:
    return float(env.data.joint(joint).qpos[0])  # type: ignore[attr-defined]


def qvel(env: object, joint: str, clip: bool = True) -> float:
    value = float(env.data.joint(joint).qvel[0])  # type: ignore[attr-defined]
    return float(np.clip(value, -10, 10)) if clip else value


def fingertip_to_target(env: object) -> list[float]:
    return list((env.get_body_com("fingertip") - env.get_body_com("target"))[:2])  # type: ignore[attr-defined]


MASKED: dict[str, Quantities] = {
    "hopper": lambda e: [
        qpos(e, "thigh_joint"),
        qpos(e, "leg_joint"),
        qpos(e, "foot_joint"),
        qvel(e, "rootx"),
        qvel(e, "rootz"),
    ],
    "halfcheetah": lambda e: [
        *(qpos(e, j) for j in ("bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot")),
        qvel(e, "rootx", clip=False),
        qvel(e, "rootz", clip=False),
    ],
    "walker2d": lambda e: [qvel(e, j) for j in ("rootx", "rootz", "rooty", "thigh_joint", "leg_joint", "foot_joint")],
    "swimmer": lambda e: [
        qpos(e, "motor1_rot"),
        qpos(e, "motor2_rot"),
        qvel(e, "slider1", clip=False),
        qvel(e, "slider2", clip=False),
        qvel(e, "free_body_rot", clip=False),
    ],
    "reacher": lambda e: [
        qpos(e, "target_x"),
        qpos(e, "target_y"),
        qvel(e, "joint0", clip=False),
        qvel(e, "joint1", clip=False),
        *fingertip_to_target(e),
    ],
    "inverted-double-pendulum": lambda e: [
        qpos(e, "slider"),
        np.sin(qpos(e, "hinge")),
        np.sin(qpos(e, "hinge2")),
        np.cos(qpos(e, "hinge")),
    ],
}


def views_after_steps(env_id: str, steps: int = 5, **kwargs: object) -> tuple[np.ndarray, np.ndarray, object]:
    full_env = gym.make(env_id, view="full", **kwargs)
    partial_env = gym.make(env_id, **kwargs)
    full, partial = full_env.reset(seed=1)[0], partial_env.reset(seed=1)[0]
    space = full_env.action_space
    for action in np.random.default_rng(0).uniform(space.low, space.high, (steps, *space.shape)):
        full, partial = full_env.step(action)[0], partial_env.step(action)[0]
    return full, partial, full_env.unwrapped


ENV_IDS = {
    "halfcheetah": "pogrl/HalfCheetah-POMDP-v0",
    "hopper": "pogrl/Hopper-POMDP-v0",
    "inverted-double-pendulum": "pogrl/InvertedDoublePendulum-POMDP-v0",
    "reacher": "pogrl/Reacher-POMDP-v0",
    "swimmer": "pogrl/Swimmer-POMDP-v0",
    "walker2d": "pogrl/Walker2d-POMDP-v0",
}


@pytest.mark.parametrize("task", sorted(MASKED))
def test_masked_dims_are_the_named_quantities(task: str) -> None:
    full, partial, env = views_after_steps(ENV_IDS[task])
    dims = list(MASKED_MUJOCO[task].dims)
    np.testing.assert_allclose(full[dims], MASKED[task](env), rtol=1e-5, atol=1e-6)
    assert np.abs(full[dims]).min() > 0  # nothing that is zero anyway
    np.testing.assert_array_equal(partial[dims], 0.0)
    np.testing.assert_array_equal(np.delete(partial, dims), np.delete(full, dims))
    assert full.shape == partial.shape == env.observation_space.shape  # type: ignore[attr-defined]


def test_inverted_double_pendulum_prose_reading_masks_sin_and_cos_of_both_poles() -> None:
    full, partial, env = views_after_steps(ENV_IDS["inverted-double-pendulum"], reading="prose")
    dims = list(PENDULUM_READINGS["prose"])
    angles = [qpos(env, "hinge"), qpos(env, "hinge2")]
    np.testing.assert_allclose(full[dims], [*np.sin(angles), *np.cos(angles)], rtol=1e-5)
    np.testing.assert_array_equal(partial[dims], 0.0)
    assert partial[0] == full[0] != 0.0  # the cart position stays


def test_mask_table_matches_the_paper_for_unchanged_layouts() -> None:
    paper = {"hopper": "2-6", "halfcheetah": "2-9", "walker2d": "8-13", "swimmer": "1-5"}
    for task, dims in paper.items():
        low, high = map(int, dims.split("-"))
        assert MASKED_MUJOCO[task].dims == tuple(range(low, high + 1))
    with pytest.raises(ValueError, match="reading"):
        make_task("inverted-double-pendulum", reading="both")
