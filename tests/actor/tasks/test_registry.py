import numpy as np
import pytest

from pogrl.actor.observation import BlindRegion, Compose, GaussianNoise, Mask
from pogrl.actor.tasks import make_task
from pogrl.actor.tasks.lunar import blind_band

TASK_IDS = [
    "rocksample-4-4",
    "rocksample-5-7",
    "rocksample-7-8",
    "lunarlander-pomdp",
    "noisy-lunarlander",
    "halfcheetah",
    "hopper",
    "inverted-double-pendulum",
    "reacher",
    "swimmer",
    "walker2d",
    "cartpole",
    "gym:Pendulum-v1",
]


@pytest.mark.parametrize("task_id", TASK_IDS)
def test_every_task_id_makes_an_env_whose_views_have_equal_size(task_id: str) -> None:
    task = make_task(task_id)
    env, model = task.make_env(), task.make_observation_model()
    obs, _ = env.reset(seed=0)
    full, partial = model.reset(obs, np.random.default_rng(0))
    assert full.shape == partial.shape == (model.view_dim(len(obs)),)
    full, partial = model.step(env.step(env.action_space.sample())[0], np.random.default_rng(0))
    assert full.shape == partial.shape
    assert full.dtype == partial.dtype == np.float32
    env.close()


def test_rocksample_discounts_and_others_do_not() -> None:
    assert make_task("rocksample-5-7").discount == 0.95
    assert make_task("hopper").discount is None


def test_partial_view_models_by_task() -> None:
    assert make_task("rocksample-5-7").make_observation_model() == Mask(tuple(range(7)))
    assert make_task("hopper").make_observation_model() == Mask((2, 3, 4, 5, 6))
    assert make_task("noisy-lunarlander").make_observation_model() == GaussianNoise(0.3)
    blind = make_task("lunarlander-pomdp").make_observation_model()
    assert isinstance(blind, BlindRegion)
    assert blind.region == blind_band(3 / 4)  # the default band: the lab's later copy
    narrow = make_task("lunarlander-pomdp", block_high=5 / 8).make_observation_model()
    assert isinstance(narrow, BlindRegion)
    assert narrow.region == blind_band(5 / 8)
    assert make_task("cartpole", mask="1,3").make_observation_model() == Mask((1, 3))


def test_gym_ids_with_a_mask_and_gym_kwargs() -> None:
    task = make_task("gym:Ant-v5", mask="51-104", include_cfrc_ext_in_observation=True)
    obs, _ = task.make_env().reset(seed=0)
    _, partial = task.make_observation_model().reset(obs, np.random.default_rng(0))
    assert len(obs) == 105
    assert not partial[51:].any()
    assert partial[:27].any()


def test_the_mask_must_fit_the_observation() -> None:
    model = make_task("gym:Ant-v5", mask="57-110").make_observation_model()
    with pytest.raises(ValueError, match="110 is outside an observation of size 105"):
        model.view_dim(105)


def test_observation_spec_replaces_the_default_and_mask_follows_it() -> None:
    spec = [{"kind": "gaussian_noise", "sigma": 0.1}]
    assert make_task("hopper", observation=spec).make_observation_model() == GaussianNoise(0.1)
    model = make_task("hopper", "0", observation=spec).make_observation_model()
    assert isinstance(model, Compose)
    assert model.stages == (GaussianNoise(0.1), Mask((0,)))


def test_custom_rocksample_layout() -> None:
    layout = {"size": 3, "start": [0, 1], "rocks": [[2, 2]]}
    task = make_task("rocksample", layout=layout, max_steps=7)
    env = task.make_env()
    env.reset(seed=0)
    assert env.unwrapped.agent_position == (0, 1)  # type: ignore[attr-defined]
    assert task.make_observation_model() == Mask((0,))


@pytest.mark.parametrize(
    ("task_id", "options", "message"),
    [
        ("nope", {}, "unknown task 'nope'"),
        ("lunarlander-pomdp", {"blockhigh": 0.7}, "option 'blockhigh'"),
        ("lunarlander-pomdp", {"block_high": 0.4}, "option 'block_high'"),
        ("rocksample-4-4", {"max_steps": 0}, "option 'max_steps'"),
        ("rocksample", {}, "option 'layout' is required"),
        ("rocksample", {"layout": {"size": 2, "start": [0, 0], "rocks": [[5, 5]]}}, "option 'layout'.*off the"),
        ("hopper", {"reading": "prose"}, "option 'reading'"),
    ],
)
def test_bad_ids_and_options_are_named(task_id: str, options: dict[str, object], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make_task(task_id, **options)
