import re
from pathlib import Path

import numpy as np
import pytest

from pogrl.actor.observation import Band, BlindRegion, Compose, GaussianNoise, Mask, RandomFreeze
from pogrl.actor.observation.spec import load_observation_spec, parse_observation_spec

STAGES = [
    {"kind": "mask", "dims": "2-4"},
    {"kind": "gaussian_noise", "sigma": 0.3, "dims": "all"},
    {"kind": "blind_region", "dim": 1, "low": 0.41, "high": 0.66},
    {"kind": "random_freeze", "p": 0.05, "frames": 5, "dims": [0, 1]},
]


def test_a_spec_builds_the_composed_models() -> None:
    model = parse_observation_spec(STAGES).build()
    assert isinstance(model, Compose)
    mask, noise, blind, freeze = model.stages
    assert mask == Mask((2, 3, 4))
    assert noise == GaussianNoise(0.3)
    assert isinstance(blind, BlindRegion)
    assert blind.region == Band(1, 0.41, 0.66)
    assert isinstance(freeze, RandomFreeze)
    assert (freeze.p, freeze.frames, freeze.dims) == (0.05, 5, (0, 1))
    assert model.view_dim(8) == 9


def test_one_stage_builds_that_model_and_each_build_is_fresh() -> None:
    spec = parse_observation_spec({"kind": "blind_region", "dim": 0, "low": 0, "high": 1})
    assert isinstance(spec.build(), BlindRegion)
    assert spec.build() is not spec.build()


@pytest.mark.parametrize(
    ("stages", "field"),
    [
        ([{"kind": "mask", "dims": "2-x"}], "observation[0].dims"),
        ([STAGES[0], {"kind": "gaussian_noise", "sigma": -1}], "observation[1].sigma"),
        ([{"kind": "blur"}], "observation[0].kind"),
        ([{"dims": "1"}], "observation[0].kind"),
        ([{"kind": "random_freeze", "p": 0.1}], "observation[0].frames"),
        ([{"kind": "random_freeze", "p": 2, "frames": 1}], "observation[0].p"),
        ([{"kind": "mask", "dims": "1", "sigma": 1}], "observation[0].sigma"),
        ([{"kind": "blind_region", "dim": 1, "low": 2, "high": 1}], "observation[0].high"),
    ],
)
def test_errors_name_the_bad_field(stages: list[dict[str, object]], field: str) -> None:
    with pytest.raises(ValueError, match="^" + re.escape(field) + ":"):
        parse_observation_spec(stages)


def test_yaml_and_toml_configs_give_the_same_spec(tmp_path: Path) -> None:
    yaml_file = tmp_path / "run.yaml"
    yaml_file.write_text(
        "task: hopper\nobservation:\n  - {kind: mask, dims: '2-4'}\n  - {kind: gaussian_noise, sigma: 0.3}\n"
    )
    toml_file = tmp_path / "run.toml"
    toml_file.write_text(
        'task = "hopper"\n[[observation]]\nkind = "mask"\ndims = "2-4"\n'
        '[[observation]]\nkind = "gaussian_noise"\nsigma = 0.3\n'
    )
    assert load_observation_spec(yaml_file) == load_observation_spec(toml_file) == parse_observation_spec(STAGES[:2])


def test_a_config_without_the_section_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "run.yaml"
    path.write_text("task: hopper\n")
    with pytest.raises(ValueError, match="no 'observation' section"):
        load_observation_spec(path)


def test_built_models_work_on_any_box_observation() -> None:
    model = parse_observation_spec(STAGES[:1]).build()
    _, partial = model.reset(np.ones(6), np.random.default_rng(0))
    np.testing.assert_array_equal(partial, [1, 1, 0, 0, 0, 1])
