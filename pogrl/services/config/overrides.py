"""`--set FIELD=VALUE` overrides of a run config, e.g. `--set ppo.lr=5e-4 --set copos.hidden=[64,64]`.

FIELD is a dotted path through the config's sections (`ppo.lr`, `bus.security.tls.mtls`, or a top-level field
such as `envs_per_actor`; below a free mapping such as `task_options` any key goes). VALUE is parsed as YAML
(a scalar, a flow list `[64, 64]` or a flow mapping `{a: 1}`; empty: null), and a number in exponent notation
such as `5e-4` is a float even where YAML 1.1 reads a string. The path is checked against the config's JSON
Schema before anything is applied; the values are then validated by the config models with everything else.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import yaml

from pogrl.services.config.schema import Schema, fields, free_mapping, section

_EXPONENT = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


class OverrideError(ValueError):
    """A `--set` item that cannot be applied; the message quotes the item and names the field."""


@dataclass(frozen=True)
class Assignment:
    path: tuple[str, ...]
    value: Any
    text: str  # the item as given, for messages


def parse_assignment(text: str) -> Assignment:
    """`section.field=value` -> Assignment; OverrideError when there is no `=`, no field or no YAML value."""
    name, equals, raw = text.partition("=")
    if not equals:
        raise OverrideError(f"invalid --set {text!r}: expected FIELD=VALUE, e.g. --set ppo.lr=5e-4")
    path = tuple(part.strip() for part in name.split("."))
    if not all(path):
        raise OverrideError(f"invalid --set {text!r}: FIELD must be dotted field names, e.g. ppo.lr")
    return Assignment(path, _value(raw, text), text)


def _value(raw: str, text: str) -> Any:
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as error:
        problem = getattr(error, "problem", None) or type(error).__name__
        raise OverrideError(f"invalid --set {text!r}: {raw.strip()!r} is not a YAML value ({problem})") from error
    if isinstance(value, str) and _EXPONENT.fullmatch(value.strip()):
        return float(value)
    return value


def check_path(schema: Schema, assignment: Assignment) -> None:
    """OverrideError unless the path names a field of the config (or a key below a free mapping)."""
    node = schema
    for depth, key in enumerate(assignment.path):
        where = ".".join(assignment.path[: depth + 1])
        known = fields(node)
        if key not in known:
            raise OverrideError(f"invalid --set {assignment.text!r}: unknown field {where}"
                                f"{_hint(known, key, assignment.path[:depth])}")
        if depth == len(assignment.path) - 1:
            return
        child = section(schema, known[key])
        if child is None:
            if free_mapping(schema, known[key]):
                return
            raise OverrideError(f"invalid --set {assignment.text!r}: {where} is a value, not a section "
                                f"(--set {where}=VALUE)")
        node = child


def _hint(known: dict[str, Schema], key: str, parent: tuple[str, ...]) -> str:
    close = difflib.get_close_matches(key, known, n=1)
    if close:
        return f" (did you mean {'.'.join((*parent, close[0]))}?)"
    return f" ({'.'.join(parent) or 'the top level'} has {', '.join(known)})"


def apply_assignments(data: dict[str, Any], assignments: Sequence[Assignment], schema: Schema) -> dict[str, Any]:
    """A copy of `data` (a config as read from YAML) with each assignment applied in order; `data` is not
    changed. A section that `data` holds as null becomes a mapping of the fields set in it."""
    merged = dict(data)
    for assignment in assignments:
        check_path(schema, assignment)
        _assign(merged, assignment)
    return merged


def _assign(data: dict[str, Any], assignment: Assignment) -> None:
    node = data
    for depth, key in enumerate(assignment.path[:-1]):
        child = node.get(key)
        if child is None:
            child = {}
        elif isinstance(child, dict):
            child = dict(child)
        else:
            where = ".".join(assignment.path[: depth + 1])
            raise OverrideError(f"invalid --set {assignment.text!r}: the config gives {where} as "
                                f"{type(child).__name__}, not as a section")
        node[key] = child
        node = child
    node[assignment.path[-1]] = assignment.value
