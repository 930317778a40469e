"""The grid config: which runs an experiment is made of (one YAML file per experiment)."""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from pogrl.learner import registry
from pogrl.services.config.settings import format_validation_error

_NAME = re.compile(r"^[A-Za-z0-9_.\-]{1,48}$")
ObsSetting = Literal["full", "partial", "guided"]
MatchKey = Literal["task", "algo", "obs", "seed"]


class GridError(ValueError):
    """A grid that cannot be expanded; the message names the cell and the field."""


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class Axes(_Frozen):
    tasks: list[str] = Field(min_length=1)  # task ids (pogrl train --task)
    algos: list[str] = Field(min_length=1)  # algorithm names (pogrl.learner.registry; plugins: the base config's)
    obs: list[ObsSetting] = Field(min_length=1)
    seeds: list[int] | int = 1  # explicit seeds, or a count n meaning seeds 0..n-1

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, value: list[int] | int) -> list[int] | int:
        seeds = list(range(value)) if isinstance(value, int) else value
        if not seeds or min(seeds) < 0 or len(set(seeds)) != len(seeds):
            raise ValueError("seeds must be a positive count or a list of distinct non-negative seeds")
        return value

    @field_validator("algos")
    @classmethod
    def _known(cls, values: list[str]) -> list[str]:
        unknown = [name for name in values if name not in registry.names()]
        if unknown:
            raise ValueError(f"unknown algorithm {', '.join(map(repr, unknown))}; known: {', '.join(registry.names())}")
        return values

    @field_validator("tasks", "algos", "obs")
    @classmethod
    def _distinct(cls, values: list[str]) -> list[str]:
        if len(set(values)) != len(values):
            raise ValueError(f"repeated entries in {values}")
        return values

    @property
    def seed_list(self) -> list[int]:
        return list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)


def matches(rule: Mapping[Any, Any], values: Mapping[str, Any]) -> bool:
    """A rule {key: value or [values]} matches when every key's value is among the rule's."""
    for key, wanted in rule.items():
        options = wanted if isinstance(wanted, list) else [wanted]
        if values.get(key) not in options:
            return False
    return True


class Override(_Frozen):
    """A named variant of every matching cell: its own run directory suffix and config on top."""

    name: str  # suffix of the method directory: algo-obs-NAME
    config: dict[str, Any] = {}  # RunConfig fields (nested sections merge)
    n_mix_fraction: float | None = Field(None, gt=0, le=1)  # n_mix = fraction * the cell's steps
    match: dict[MatchKey, Any] = {}  # only cells matching this ({obs: guided}); default every cell

    @field_validator("name")
    @classmethod
    def _name(cls, value: str) -> str:
        if not _NAME.fullmatch(value):
            raise ValueError(f"{value!r}: an override name is 1-48 of A-Z a-z 0-9 _ . -")
        return value

    def applies(self, values: dict[str, Any]) -> bool:
        return matches(self.match, values)


class GridConfig(_Frozen):
    name: str  # names the experiment (report files, run ids)
    description: str = ""
    base: dict[str, Any] = {}  # RunConfig fields applied to every cell
    axes: Axes
    task_overrides: dict[str, dict[str, Any]] = {}  # per task id: RunConfig fields on top of base
    algo_overrides: dict[str, dict[str, Any]] = {}  # per algo: RunConfig fields on top of the task's
    overrides: list[Override] = []  # named variants; none: one variant per cell without a suffix
    exclude: list[dict[MatchKey, Any]] = []  # cells to leave out, e.g. {algo: trpo, obs: guided}

    @field_validator("name")
    @classmethod
    def _name(cls, value: str) -> str:
        if not _NAME.fullmatch(value):
            raise ValueError(f"{value!r}: an experiment name is 1-48 of A-Z a-z 0-9 _ . -")
        return value

    @model_validator(mode="before")
    @classmethod
    def _plugins(cls, data: Any) -> Any:
        """The base config's plugins, imported before the axes name their algorithms."""
        plugins = data.get("base", {}).get("plugins") if isinstance(data, dict) and isinstance(
            data.get("base"), dict) else None
        if isinstance(plugins, list) and all(isinstance(p, str) for p in plugins):
            registry.load_plugins(plugins)
        return data

    @model_validator(mode="after")
    def _check(self) -> GridConfig:
        for key in ("task", "algo", "obs", "seed"):
            if key in self.base:
                raise ValueError(f"base.{key}: set by the axes, not by base")
        unknown = set(self.task_overrides) - set(self.axes.tasks)
        if unknown:
            raise ValueError(f"task_overrides: {sorted(unknown)} not in axes.tasks")
        unknown = set(self.algo_overrides) - set(self.axes.algos)
        if unknown:
            raise ValueError(f"algo_overrides: {sorted(unknown)} not in axes.algos")
        names = [o.name for o in self.overrides]
        if len(set(names)) != len(names):
            raise ValueError(f"overrides: repeated names in {names}")
        return self


def load_grid(path: Path) -> GridConfig:
    """A grid config from YAML; GridError names the offending field."""
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise GridError(f"{path}: {error}") from error
    if not isinstance(data, dict):
        raise GridError(f"{path}: a grid config is a mapping at the top level")
    return parse_grid(data, str(path))


def parse_grid(data: dict[str, Any], source: str = "grid") -> GridConfig:
    try:
        return GridConfig.model_validate(data)
    except ValidationError as error:
        message = format_validation_error(error).replace("invalid config", "invalid grid", 1)
        raise GridError(f"{source}: {message}") from error
