"""Task options: validated keyword arguments of `make_task`, with errors that name the field."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError


class TaskOptions(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


Options = TypeVar("Options", bound=TaskOptions)


def read_options(model: type[Options], task_id: str, options: Mapping[str, Any]) -> Options:
    """`options` validated as `model`; ValueError("task 'x': option 'field': why") otherwise."""
    try:
        return model.model_validate(dict(options))
    except ValidationError as error:
        first = error.errors()[0]
        field = ".".join(str(part) for part in first["loc"]) or "options"
        known = ", ".join(model.model_fields) or "none"
        raise ValueError(f"task {task_id!r}: option {field!r}: {first['msg']} (options: {known})") from None
