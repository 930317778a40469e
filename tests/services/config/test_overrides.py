"""`--set FIELD=VALUE`: YAML values at any depth, --config < --set < flags, presets only fill what is unset,
and every bad item is one ConfigError naming the item and the full field path."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from pogrl.services.config.overrides import parse_assignment
from pogrl.services.config.settings import ConfigError, build_config, load_config


def test_values_are_parsed_as_yaml_and_validated_by_the_models() -> None:
    config = build_config({}, ["ppo.lr=5e-4", "ppo.hidden=[64, 32]", "ppo.obs_norm=true", "max_policy_lag=null",
                               "mask=1,3", "schedule.table=[[0, 0.0], [10, 1.0]]", "bus.security.usrpwd.user=a=b"])
    assert config.ppo.lr == 5e-4
    assert config.ppo.hidden == (64, 32)
    assert config.ppo.obs_norm is True
    assert config.max_policy_lag is None
    assert config.mask == "1,3"
    assert config.schedule.table == [(0, 0.0), (10, 1.0)]
    assert config.bus.security.usrpwd is not None
    assert config.bus.security.usrpwd.user == "a=b"  # only the first "=" separates


@pytest.mark.parametrize(("raw", "value"), [("5e-4", 5e-4), ("1E3", 1000.0), ("-2.5e+1", -25.0), (".5e1", 5.0)])
def test_exponent_notation_is_a_float_where_yaml_1_1_reads_a_string(raw: str, value: float) -> None:
    assert parse_assignment(f"task_options.rate={raw}").value == value  # untyped: no model would coerce it
    assert build_config({}, [f"sac.target_entropy={raw}"]).sac.target_entropy == value
    bound = build_config({}, [f"copos.entropy_bound_discrete={raw.lstrip('-')}"]).copos.entropy_bound_discrete
    assert bound == abs(value)


def test_a_flag_wins_over_set_and_set_over_the_config_file(tmp_path: Path) -> None:
    path = tmp_path / "run.yaml"
    path.write_text("steps: 1000\nseed: 1\nppo: {lr: 0.1, epochs: 3}\n")
    config = load_config(path, ["steps=2000", "seed=2", "ppo.lr=0.2"], steps=3000)
    assert (config.steps, config.seed) == (3000, 2)
    assert (config.ppo.lr, config.ppo.epochs) == (0.2, 3)  # the file's other fields in the section stay


def test_the_last_set_of_a_field_wins() -> None:
    assert build_config({}, ["seed=1", "seed=7"]).seed == 7


def test_a_task_preset_fills_only_what_set_leaves_unset() -> None:
    config = build_config({"task": "hopper", "algo": "copos"}, ["copos.batch_steps=3000"])
    assert config.copos.batch_steps == 3000  # preset: 2000
    assert config.copos.entropy_exact_continuous  # from the preset
    assert build_config({}, ["task=hopper", "algo=trpo"]).trpo.batch_steps == 2000  # a --set task gets its preset


def test_the_given_dict_is_not_changed() -> None:
    base: dict[str, Any] = {"ppo": {"lr": 0.1}, "bus": {"security": {"tls": None}}}
    build_config(base, ["ppo.epochs=2", "bus.multicast_scouting=false"])
    assert base == {"ppo": {"lr": 0.1}, "bus": {"security": {"tls": None}}}


def test_a_section_given_as_null_becomes_the_fields_set_in_it() -> None:
    config = build_config({"bus": {"security": {"tls": None}}},
                          ["bus.security.tls.root_ca_certificate=/certs/ca.pem", "bus.security.tls.mtls=true"])
    assert config.bus.security.tls is not None
    assert str(config.bus.security.tls.root_ca_certificate) == "/certs/ca.pem"
    assert config.bus.security.tls.mtls


def test_any_key_goes_below_a_free_mapping_and_the_task_validates_it() -> None:
    assert build_config({"task": "lunarlander-pomdp"}, ["task_options.max_steps=50"]).task_options == {"max_steps": 50}
    with pytest.raises(ConfigError, match="max_stepz"):
        build_config({"task": "lunarlander-pomdp"}, ["task_options.max_stepz=50"])


@pytest.mark.parametrize(
    ("item", "expected"),
    [
        ("ppo.lr", "expected FIELD=VALUE"),
        ("=3", "FIELD must be dotted field names"),
        ("ppo..lr=3", "FIELD must be dotted field names"),
        ("ppo.lrr=1", "unknown field ppo.lrr (did you mean ppo.lr?)"),
        ("ppo-lstm.lr=1", "unknown field ppo-lstm (did you mean ppo_lstm?)"),
        ("ppo.zzz=1", "unknown field ppo.zzz (ppo has batch_steps, "),
        ("bus.security.tls.certfile=x", "unknown field bus.security.tls.certfile"),
        ("nosuchsection.field=1", "unknown field nosuchsection"),
        ("steps.x=1", "steps is a value, not a section"),
        ("copos.hidden=[64,", "'[64,' is not a YAML value"),
        ("ppo.lr=fast", "ppo.lr: Input should be a valid number"),
        ("copos.hidden=[64, x]", "copos.hidden.1: Input should be a valid integer"),
        ("ppo.activation=sigmoid", "ppo.activation: Input should be 'tanh' or 'relu'"),
        ("ppo=3", "ppo: Input should be"),
    ],
)
def test_a_bad_item_is_one_line_naming_the_field(item: str, expected: str) -> None:
    with pytest.raises(ConfigError) as info:
        build_config({}, [item])
    message = str(info.value)
    assert expected in message
    assert "\n" not in message
    if not message.startswith("invalid config"):
        assert repr(item) in message  # the item itself is quoted


def test_a_section_the_config_file_gives_as_a_value_is_named(tmp_path: Path) -> None:
    path = tmp_path / "run.yaml"
    path.write_text("ppo: 3\n")
    with pytest.raises(ConfigError, match=r"the config gives ppo as int, not as a section"):
        load_config(path, ["ppo.lr=0.1"])
