"""RunConfig: errors name their field, YAML round trips, CLI overrides of None leave the file's value."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from pogrl.learner.ppo import PPOConfig
from pogrl.services.config.settings import BusSettings, ConfigError, RunConfig, build_config, dump_config, load_config


@pytest.mark.parametrize(
    ("data", "field"),
    [
        ({"stepz": 10}, "stepz"),
        ({"steps": 0}, "steps"),
        ({"steps": "many"}, "steps"),
        ({"obs": "sometimes"}, "obs"),
        ({"run_id": "has space"}, "run_id"),
        ({"run_id": "run\n"}, "run_id"),
        ({"ppo": {"epochz": 3}}, "ppo.epochz"),
        ({"ppo": {"minibatches": 0}}, "minibatches"),
        ({"ppo": {"batch_steps": 4, "minibatches": 8}}, "minibatches"),
        ({"ppo": {"activation": "sigmoid"}}, "ppo.activation"),
        ({"bus": {"connect": ["nonsense"]}}, "bus.connect"),
        ({"bus": {"listen": ["tcp/127.0.0.1:7447", "7448"]}}, "bus.listen"),
        ({"bus": {"mode": "server"}}, "bus.mode"),
        ({"bus": {"conect": []}}, "bus.conect"),
        ({"bus": {"connect_timeout_s": 0}}, "bus.connect_timeout_s"),
        ({"obs": "full", "n_mix": 10}, "n_mix"),
        ({"max_policy_lag": -1}, "max_policy_lag"),
        ({"max_policy_lag": "two"}, "max_policy_lag"),
        ({"sac": {"replay_checkpoint_every": -1}}, "sac"),
        ({"sac_max_ahead_steps": 10}, "sac.max_ahead_steps"),
        ({"algo": "trpo", "max_policy_lag": 1}, "max_policy_lag"),
    ],
)
def test_bad_config_names_the_field(data: dict[str, Any], field: str) -> None:
    with pytest.raises(ConfigError, match="invalid config") as info:
        build_config(data)
    assert field in str(info.value)
    assert isinstance(info.value, ValueError)


def test_defaults() -> None:
    config = build_config()
    assert config == RunConfig()
    assert config.ppo == PPOConfig()
    assert config.bus == BusSettings()
    assert config.bus.multicast_scouting is False
    assert config.obs == "guided"


def test_yaml_round_trip(tmp_path: Path) -> None:
    config = build_config(
        {
            "run_id": "exp-1.a",
            "task": "gym:LunarLander-v3",
            "mask": "2-6",
            "n_mix": 500,
            "ppo": {"hidden": [32, 16], "minibatches": 4, "batch_steps": 64, "normalize_advantages": False},
            "bus": {"mode": "peer", "connect": ["tcp/127.0.0.1:7447"], "listen": ["tcp/127.0.0.1:7448"]},
        }
    )
    assert config.ppo.hidden == (32, 16)
    path = tmp_path / "config.yaml"
    dump_config(config, path)
    loaded = load_config(path)
    assert loaded == config
    assert loaded.ppo == config.ppo


def test_none_overrides_leave_the_file_value(tmp_path: Path) -> None:
    path = tmp_path / "config.yaml"
    path.write_text("steps: 5000\nseed: 3\nobs: guided\nn_mix: 100\n")
    config = load_config(path, steps=None, seed=7, n_mix=None, actors=None)
    assert config.steps == 5000  # None means "not given on the command line"
    assert config.seed == 7  # a given override wins
    assert config.n_mix == 100
    assert config.actors == RunConfig().actors


def test_override_is_validated_too(tmp_path: Path) -> None:
    path = tmp_path / "config.yaml"
    path.write_text("steps: 5000\n")
    with pytest.raises(ConfigError, match="steps"):
        load_config(path, steps=-1)


def test_empty_and_missing_files(tmp_path: Path) -> None:
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert load_config(empty) == RunConfig()
    assert load_config(None, steps=10).steps == 10


def test_non_mapping_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_config(path)


def test_config_is_frozen() -> None:
    config = build_config()
    with pytest.raises(ValueError, match="frozen"):
        config.steps = 3  # type: ignore[misc]


def test_max_policy_lag_defaults_by_algorithm() -> None:
    assert build_config({"algo": "ppo"}).policy_lag_limit == 0  # every batch of one version
    assert build_config({"algo": "sac", "task": "gym:Pendulum-v1"}).policy_lag_limit is None  # no limit
    assert build_config({"algo": "ppo", "max_policy_lag": 2}).policy_lag_limit == 2
    assert build_config({"algo": "sac", "task": "gym:Pendulum-v1", "max_policy_lag": 3}).policy_lag_limit == 3


def test_relabel_mode_acts_full_until_mixing_ends_then_partial() -> None:
    relabel = build_config({"task": "cartpole", "mask": "1", "obs": "guided", "guided_mode": "relabel"})
    assert [relabel.acting_p_partial(p) for p in (0.0, 0.4, 0.999, 1.0)] == [0.0, 0.0, 0.0, 1.0]
    act = build_config({"task": "cartpole", "mask": "1", "obs": "guided"})
    assert [act.acting_p_partial(p) for p in (0.0, 0.4, 1.0)] == [0.0, 0.4, 1.0]
