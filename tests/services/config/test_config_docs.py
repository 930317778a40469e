"""The config's descriptions come from the models: every field has one, `pogrl config show` loads back to the
config `pogrl train` writes, and the committed docs/configuration.md is what the models generate."""

from __future__ import annotations

import typing
from pathlib import Path
from typing import Any

import pytest
import yaml

from pogrl.actor.evaluation import EvalView
from pogrl.cli.config import reference
from pogrl.learner.export import Format
from pogrl.services.config.choices import ExportFormat, View
from pogrl.services.config.docs import commented_yaml, flow_yaml
from pogrl.services.config.schema import default_text, fields, sections, type_text
from pogrl.services.config.settings import build_config, dump_config, run_config_schema

DOCS = Path(__file__).resolve().parents[3] / "docs" / "configuration.md"
SECTIONS = {"", "schedule", "ppo", "ppo_lstm", "copos", "trpo", "sac", "distill", "distill.teacher_spec",
            "bus", "bus.security", "bus.security.tls",
            "bus.security.usrpwd", "api"}


def test_every_section_of_the_run_config_is_found() -> None:
    assert {name for name, _, _ in sections(run_config_schema())} == SECTIONS


def test_every_field_has_a_description() -> None:
    schema = run_config_schema()
    missing = [f"{name}.{field}" for name, _, node in sections(schema) for field, prop in fields(node).items()
               if not prop.get("description", "").strip()]
    assert missing == []


def test_descriptions_come_from_the_field_docstrings() -> None:
    schema = run_config_schema()
    nodes = {name: node for name, _, node in sections(schema)}
    assert fields(nodes["ppo"])["clip"]["description"] == "Clipping range of the probability ratio."
    assert fields(nodes["copos"])["kl"]["description"].startswith("epsilon: the bound on the mean KL")
    assert fields(nodes["api"])["port"]["description"].startswith("Port to serve on")
    assert fields(nodes[""])["steps"]["description"] == "Sample budget of the run."


@pytest.mark.parametrize(
    ("prop", "text"),
    [
        ({"type": "integer", "minimum": 1}, "int >= 1"),
        ({"anyOf": [{"type": "integer", "exclusiveMinimum": 0}, {"type": "null"}]}, "int > 0 or null"),
        ({"enum": ["tanh", "relu"], "type": "string"}, '"tanh" or "relu"'),
        ({"anyOf": [{"type": "number"}, {"const": "auto", "type": "string"}]}, 'float or "auto"'),
        ({"type": "array", "items": {"type": "array", "prefixItems": [{"type": "integer"}, {"type": "number"}]}},
         "list of [int, float]"),
        ({"type": "string", "format": "path"}, "path"),
        ({"type": "array", "items": {"enum": ["a", "b"]}, "minItems": 1}, 'list of ("a" or "b"), at least 1'),
        ({"$ref": "#/$defs/PPOConfig"}, "section"),
    ],
)
def test_type_text(prop: dict[str, Any], text: str) -> None:
    assert type_text(prop) == text


def test_a_field_without_a_default_is_required_or_computed() -> None:
    node = {"properties": {"a": {"type": "string"}, "b": {"type": "array"}, "c": {"default": [64, 64]}},
            "required": ["a"]}
    assert [default_text(node, field) for field in "abc"] == ["required", "computed", "[64, 64]"]
    nodes = {name: node for name, _, node in sections(run_config_schema())}
    assert default_text(nodes["bus.security.tls"], "root_ca_certificate") == "required"


@pytest.mark.parametrize(
    "data",
    [{"task": "rocksample-4-4", "algo": "copos"}, {"task": "hopper", "algo": "sac", "obs": "partial"},
     {"task": "cartpole", "mask": "1,3", "schedule": {"kind": "table", "table": [[0, 0.0], [100, 1.0]]},
      "task_options": {}, "bus": {"security": {"access_control": {"enabled": True, "rules": []}}}}],
)
def test_show_loads_back_to_what_train_writes(data: dict[str, Any], tmp_path: Path) -> None:
    config = build_config(data)
    text = commented_yaml(config.model_dump(mode="json"), run_config_schema(), ["header"])
    dump_config(config, tmp_path / "config.yaml")
    assert yaml.safe_load(text) == yaml.safe_load((tmp_path / "config.yaml").read_text())
    assert build_config(yaml.safe_load(text)) == config


@pytest.mark.parametrize("value", ["abc...", "...", "1,3", "yes", "", "a: b", "#x", None, 3e-4, [[0, 0.0]],
                                   {"a": [1, {"b": None}]}])
def test_a_value_is_one_line_of_yaml_that_loads_back(value: Any) -> None:
    text = flow_yaml(value)
    assert "\n" not in text
    assert yaml.safe_load(text) == value


def test_show_puts_each_fields_description_and_default_above_it() -> None:
    config = build_config({"task": "hopper", "algo": "copos"}, ["copos.hidden=[64, 64]"])
    lines = commented_yaml(config.model_dump(mode="json"), run_config_schema(), []).splitlines()
    copos = lines.index("copos:")
    assert lines[copos - 1] == "# COPOS's settings (algo: copos)."
    batch = lines.index("  batch_steps: 2000", copos)  # the hopper preset, beside the model's default
    assert lines[batch - 1].startswith("  # Samples per update")
    assert lines[batch - 1].endswith("[default: 5000]")
    assert lines[lines.index("  hidden: [64, 64]", copos) - 1].endswith("[default: [32, 32]]")


def test_the_committed_reference_is_the_generated_one() -> None:
    assert DOCS.read_text(encoding="utf-8") == reference(), \
        "docs/configuration.md is stale: run `pogrl config docs > docs/configuration.md`"


def test_the_reference_names_every_field() -> None:
    text = reference()
    schema = run_config_schema()
    for name, _, node in sections(schema):
        assert f"## `{name}`" in text or not name
        for field in fields(node):
            assert f"| `{field}` |" in text


def test_the_light_choices_match_the_modules_that_use_them() -> None:
    assert typing.get_args(ExportFormat) == typing.get_args(Format)
    assert set(typing.get_args(View)) == set(typing.get_args(EvalView))
