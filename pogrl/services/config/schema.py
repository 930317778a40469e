"""Reading a config model's JSON Schema (pydantic's `model_json_schema()`): its sections, fields and types.

The schema is the one description of the run config that `--set`, `pogrl config show` and the generated
reference (docs/configuration.md) all read, so the three cannot disagree with the models.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any

Schema = dict[str, Any]

_SCALARS = {"integer": "int", "number": "float", "boolean": "bool", "null": "null", "object": "mapping"}
_BOUNDS = (("minimum", ">="), ("exclusiveMinimum", ">"), ("maximum", "<="), ("exclusiveMaximum", "<"))


def _target(root: Schema, prop: Schema) -> Schema:
    ref = prop.get("$ref")
    return root["$defs"][ref.rsplit("/", 1)[-1]] if isinstance(ref, str) else prop


def _branches(root: Schema, prop: Schema) -> list[Schema]:
    return [_target(root, branch) for branch in prop.get("anyOf", [prop])]


def section(root: Schema, prop: Schema) -> Schema | None:
    """The object schema with named fields that `prop` holds (also when it may be null), else None."""
    found = [branch for branch in _branches(root, prop) if "properties" in branch]
    return found[0] if found else None


def free_mapping(root: Schema, prop: Schema) -> bool:
    """Whether `prop` is a mapping of any keys (e.g. task_options), which the schema does not name."""
    return any(branch.get("type") == "object" and "properties" not in branch for branch in _branches(root, prop))


def fields(node: Schema) -> dict[str, Schema]:
    properties: dict[str, Schema] = node.get("properties", {})
    return properties


def description(prop: Schema) -> str:
    """A field's description in one paragraph."""
    return " ".join(str(prop.get("description", "")).split())


def default_text(node: Schema, field: str) -> str:
    """The default of `node`'s `field` as JSON (also valid YAML); "required" when it has none, "computed" when
    a function makes it (pydantic's `default_factory`, which the schema does not hold)."""
    prop = fields(node)[field]
    if "default" in prop:
        return json.dumps(prop["default"])
    return "required" if field in node.get("required", []) else "computed"


def type_text(prop: Schema, section_text: str = "section") -> str:
    """A short, readable type: `int >= 1 or null`, `"tanh" or "relu"`, `list of int`, ... (`section_text` for
    a section)."""
    if "anyOf" in prop:
        return " or ".join(type_text(branch, section_text) for branch in prop["anyOf"])
    if "$ref" in prop:
        return section_text
    if "const" in prop:
        return json.dumps(prop["const"])
    if "enum" in prop:
        return " or ".join(json.dumps(value) for value in prop["enum"])
    kind = prop.get("type")
    if kind == "array":
        if "prefixItems" in prop:
            return "[" + ", ".join(type_text(item) for item in prop["prefixItems"]) + "]"
        items = type_text(prop.get("items", {}))
        least = f", at least {prop['minItems']}" if "minItems" in prop else ""
        return f"list of ({items}){least}" if " or " in items else f"list of {items}{least}"
    if kind == "string":
        text = "path" if prop.get("format") == "path" else "str"
        return text + (f" matching `{prop['pattern']}`" if "pattern" in prop else "")
    text = _SCALARS.get(str(kind), "any")
    bounds = [f"{sign} {json.dumps(prop[key])}" for key, sign in _BOUNDS if key in prop]
    return " ".join([text, *bounds]) if bounds else text


def sections(root: Schema, node: Schema | None = None, name: str = "",
             prop: Schema | None = None) -> Iterator[tuple[str, Schema, Schema]]:
    """(dotted name, the field that holds it, object schema) of every section, parents before children; the
    top level's name is "" and its field {}."""
    node = root if node is None else node
    yield name, prop or {}, node
    for field, child_prop in fields(node).items():
        child = section(root, child_prop)
        if child is not None:
            yield from sections(root, child, f"{name}.{field}" if name else field, child_prop)
