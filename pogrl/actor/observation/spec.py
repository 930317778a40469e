"""The observation spec a run config can carry, validated, and the models it builds.

In YAML, a list of stages applied in order (dims: "2-6", [2, 3] or "all"):

    observation:
      - {kind: mask, dims: "2-6"}
      - {kind: gaussian_noise, sigma: 0.3}
      - {kind: blind_region, dim: 1, low: 0.41, high: 0.66}
      - {kind: random_freeze, p: 0.05, frames: 5, dims: "0-2"}

In TOML the same list is an array of tables, `[[observation]]`.
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    TypeAdapter,
    ValidationError,
    ValidationInfo,
    field_validator,
)

from pogrl.actor.observation.base import Stage
from pogrl.actor.observation.blind import Band, BlindRegion
from pogrl.actor.observation.compose import Compose
from pogrl.actor.observation.freeze import RandomFreeze
from pogrl.actor.observation.mask import Mask, parse_dims
from pogrl.actor.observation.noise import GaussianNoise


def _read_dims(value: object) -> object:
    if isinstance(value, str):
        return None if value.strip().lower() == "all" else parse_dims(value)
    if isinstance(value, int):
        return (value,)
    return value


Dims = Annotated[tuple[Annotated[int, Field(ge=0)], ...], BeforeValidator(_read_dims)]
AllOrDims = Annotated[tuple[Annotated[int, Field(ge=0)], ...] | None, BeforeValidator(_read_dims)]


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class MaskSpec(_Spec):
    kind: Literal["mask"]
    dims: Dims

    def build(self) -> Stage:
        return Mask(self.dims)


class GaussianNoiseSpec(_Spec):
    kind: Literal["gaussian_noise"]
    sigma: float = Field(gt=0)
    dims: AllOrDims = None

    def build(self) -> Stage:
        return GaussianNoise(self.sigma, self.dims)


class BlindRegionSpec(_Spec):
    """A band `low < full[dim] < high` on the full observation."""

    kind: Literal["blind_region"]
    dim: int = Field(ge=0)
    low: float
    high: float

    @field_validator("high")
    @classmethod
    def _above_low(cls, high: float, info: ValidationInfo) -> float:
        low = info.data.get("low")
        if low is not None and not low < high:
            raise ValueError(f"must be above low ({low})")
        return high

    def build(self) -> Stage:
        return BlindRegion(Band(self.dim, self.low, self.high))


class RandomFreezeSpec(_Spec):
    kind: Literal["random_freeze"]
    p: float = Field(ge=0, le=1)
    frames: int = Field(ge=1)
    dims: AllOrDims = None

    def build(self) -> Stage:
        return RandomFreeze(self.p, self.frames, self.dims)


StageSpec = Annotated[MaskSpec | GaussianNoiseSpec | BlindRegionSpec | RandomFreezeSpec, Field(discriminator="kind")]


class ObservationSpec(_Spec):
    """Stages applied in order to make the partial view; an empty list leaves it full."""

    stages: tuple[StageSpec, ...] = ()

    def build(self) -> Stage:
        """A fresh model (models keep per-episode state: build one per environment)."""
        if len(self.stages) == 1:
            return self.stages[0].build()
        return Compose(stage.build() for stage in self.stages)


_STAGES = TypeAdapter(tuple[StageSpec, ...])


def _location(loc: tuple[int | str, ...], error_type: str) -> str:
    text = "observation"
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        elif part not in {"mask", "gaussian_noise", "blind_region", "random_freeze"}:
            text += f".{part}"  # the discriminator's branch name adds nothing
    if error_type.startswith("union_tag"):
        text += ".kind"
    return text


def parse_observation_spec(data: ObservationSpec | Sequence[Any] | Mapping[str, Any]) -> ObservationSpec:
    """A spec from a list of stage tables (or one table); ValueError names the bad field."""
    if isinstance(data, ObservationSpec):
        return data
    items = [data] if isinstance(data, Mapping) else data
    if isinstance(items, str | bytes) or not isinstance(items, Sequence):
        raise ValueError(f"observation: expected a list of stages, got {type(data).__name__}")
    try:
        return ObservationSpec(stages=_STAGES.validate_python(list(items)))
    except ValidationError as error:
        first = error.errors()[0]
        raise ValueError(f"{_location(first['loc'], first['type'])}: {first['msg']}") from None


def load_observation_spec(path: str | Path, key: str = "observation") -> ObservationSpec:
    """Read `key` from a YAML (.yaml/.yml), TOML (.toml) or JSON (.json) run config."""
    path = Path(path)
    text = path.read_text()
    if path.suffix == ".toml":
        config: Any = tomllib.loads(text)
    elif path.suffix == ".json":
        config = json.loads(text)
    else:
        config = yaml.safe_load(text)
    if not isinstance(config, Mapping) or key not in config:
        raise ValueError(f"{path}: no {key!r} section")
    return parse_observation_spec(config[key])
