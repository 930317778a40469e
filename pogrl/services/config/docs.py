"""The run config for people: a resolved config as commented YAML (`pogrl config show`) and the reference of
every field (`pogrl config docs`, committed as docs/configuration.md), both from the models' JSON Schema."""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import yaml

from pogrl.services.config.schema import Schema, default_text, description, fields, section, sections, type_text

COMMENT_WIDTH = 110
_NBSP = "\u00a0"  # keeps "[default: X]" on one line: textwrap does not break there


def flow_yaml(value: Any) -> str:
    """`value` as one line of YAML (flow style for lists and mappings)."""
    lines = yaml.safe_dump(value, default_flow_style=True, sort_keys=False, width=1_000_000).splitlines()
    return " ".join(lines[:-1] if len(lines) > 1 and lines[-1] == "..." else lines)  # "...": a document's end


def commented_yaml(values: Mapping[str, Any], schema: Schema, header: list[str]) -> str:
    """`values` (a config's `model_dump(mode="json")`) as YAML with each field's description and default above
    it; it loads back to `values`."""
    lines = [f"# {line}" for line in header] + ([""] if header else [])
    _emit(values, schema, schema, 0, lines)
    return "\n".join(lines) + "\n"


def _emit(values: Mapping[str, Any], node: Schema, root: Schema, indent: int, lines: list[str]) -> None:
    pad = " " * indent
    after_section = False
    for name, value in values.items():
        prop = fields(node).get(name, {})
        child = section(root, prop) if isinstance(value, dict) else None
        if indent == 0 and (child is not None or after_section):
            lines.append("")
        after_section = child is not None
        note = "" if child is not None else " " + f"[{_default_note(node, name)}]".replace(" ", _NBSP)
        comment = textwrap.wrap(description(prop) + note, COMMENT_WIDTH - indent, initial_indent=f"{pad}# ",
                                subsequent_indent=f"{pad}# ", break_long_words=False, break_on_hyphens=False)
        lines.extend(line.replace(_NBSP, " ") for line in comment)
        if child is not None:
            lines.append(f"{pad}{name}:")
            _emit(value, child, root, indent + 2, lines)
        else:
            lines.append(f"{pad}{name}: {flow_yaml(value)}")


def _default_note(node: Schema, field: str) -> str:
    prop = fields(node).get(field, {})
    return f"default: {flow_yaml(prop['default'])}" if "default" in prop else default_text(node, field)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("<", "&lt;")


def _table(name: str, node: Schema, root: Schema) -> list[str]:
    rows = ["| Field | Type | Default | Description |", "|---|---|---|---|"]
    for field, prop in fields(node).items():
        path = f"{name}.{field}" if name else field
        kind = type_text(prop, section_text=f"section `{path}`")
        always_a_section = section(root, prop) is not None and "anyOf" not in prop
        default = "" if always_a_section else f"`{default_text(node, field)}`"
        rows.append(f"| `{field}` | {_cell(kind)} | {_cell(default)} | {_cell(description(prop))} |")
    return rows


def _preset_rows(presets: Sequence[PresetRow]) -> list[str]:
    rows = ["| Preset | Tasks | Fields it sets where the config leaves them unset | Why |", "|---|---|---|---|"]
    for row in presets:
        prefix = f"{row.section}." if row.section else ""
        items = [f"`{prefix}{field}: {flow_yaml(value)}`" for field, value in row.fields.items()]
        tasks = ", ".join(f"`{task}`" for task in row.tasks)
        rows.append(f"| `{row.name}` | {tasks} | {', '.join(items)} | {_cell(row.why)} |")
    return rows


@dataclass(frozen=True)
class PresetRow:
    name: str
    section: str | None  # None: top-level fields
    tasks: tuple[str, ...]
    fields: Mapping[str, Any]
    why: str


INTRO = """\
A run is configured by one YAML mapping: `pogrl train --config FILE`, and the `--config` of every role
started alone (`pogrl learner`, `pogrl actor`, ...). A run directory's `config.yaml` is the resolved
config of that run, every field written out.

Where a field's value comes from, the later winning:

1. its default (the tables below);
2. the presets of the task and algorithm ([the last table](#presets)), only where nothing below sets the field
   (`presets` names them; config.yaml lists those applied);
3. `--config FILE`;
4. `--set FIELD=VALUE` (repeatable): FIELD is a dotted path (`ppo.lr`, `copos.hidden`,
   `bus.security.tls.mtls`, a top-level field such as `envs_per_actor`, or a key below `task_options`),
   VALUE is YAML (`5e-4`, `true`, `null`, `[64, 64]`, `{max_steps: 50}`; quote it for the shell);
5. the flags of `pogrl train` (`--task`, `--algo`, `--obs`, `--steps`, `--actors`, `--seed`, `--mask`,
   `--n-mix`, `--guided-mode`).

`pogrl train --resume RUN_DIR` keeps the run's own `config.yaml` (only `--steps` and `--actors` may change)
and refuses `--set`. Every value is validated by the models; a bad one ends the command with one line that
names the field (exit code 2). `pogrl config show --task T --algo A [--set ...]` prints the config a
`pogrl train` with the same flags would write, each field with its description and default;
`pogrl config schema` prints the JSON Schema."""


def markdown_reference(schema: Schema, presets: Sequence[PresetRow]) -> str:
    """The Markdown reference of every field, section by section, and the presets."""
    lines = ["# Configuration", "",
             "<!-- Generated from the config models by `pogrl config docs > docs/configuration.md`: edit the "
             "field docstrings in the models, not this file. -->", "", INTRO]
    for name, prop, node in sections(schema):
        title = f"`{name}`" if name else "Top level"
        lines += ["", f"## {title}", ""]
        intro = description(node) or description(prop)
        if intro:
            lines += [intro, ""]
        lines += _table(name, node, schema)
    lines += ["", "## Presets", "", *_preset_rows(presets)]
    return "\n".join(lines) + "\n"
