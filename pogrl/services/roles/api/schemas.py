"""Request and response models of the HTTP API (requests forbid unknown fields)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from pogrl.services.roles.api.aggregator import Snapshot

# -- requests ------------------------------------------------------------------------------------


class _Request(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SimpleCommandRequest(_Request):
    command: Literal["pause", "resume", "checkpoint", "stop"]
    issued_by: str = Field("", max_length=64, pattern=r"^[A-Za-z0-9_.@\- ]*$")  # who asks, for the record


class SetScheduleRequest(_Request):
    """Change the mixing schedule from the next learner iteration on (recorded in the run's config history)."""

    model_config = ConfigDict(extra="forbid", frozen=True, json_schema_extra={
        # the validator's rules, for clients and schema-driven tests: at least one of the two, and no
        # n_mix with a constant schedule
        "anyOf": [{"required": ["n_mix"], "properties": {"n_mix": {"type": "integer"}}},
                  {"required": ["schedule"], "properties": {"schedule": {"type": "string"}}}],
        "not": {"required": ["n_mix", "schedule"],
                "properties": {"n_mix": {"type": "integer"}, "schedule": {"enum": ["full", "partial"]}}},
    })

    command: Literal["set_schedule"]
    n_mix: int | None = Field(None, ge=1, le=10**12)  # samples until p_partial reaches 1
    schedule: Literal["linear", "full", "partial"] | None = None  # linear is guided; full/partial are constant
    issued_by: str = Field("", max_length=64, pattern=r"^[A-Za-z0-9_.@\- ]*$")

    @model_validator(mode="after")
    def _something(self) -> SetScheduleRequest:
        if self.n_mix is None and self.schedule is None:
            raise ValueError("set_schedule needs n_mix, schedule or both")
        if self.n_mix is not None and self.schedule in ("full", "partial"):
            raise ValueError(f"n_mix only applies to the linear schedule, not {self.schedule!r}")
        return self


ControlRequest = Annotated[SimpleCommandRequest | SetScheduleRequest, Field(discriminator="command")]

# -- responses -----------------------------------------------------------------------------------


class ErrorResponse(BaseModel):
    error: str  # a short code: unauthorized, forbidden, validation, not_found, ...
    message: str  # what went wrong, for people
    details: list[dict[str, object]] = []  # validation errors: location and message


def error_responses(*codes: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI `responses` for error codes answered with an ErrorResponse."""
    return {code: {"model": ErrorResponse} for code in codes}


class HealthResponse(BaseModel):
    status: Literal["ok"]


class ReadyResponse(BaseModel):
    ready: bool
    bus: bool  # subscriptions declared and drained
    scheduler_seen: bool  # a MixingState has arrived
    learner_seen: bool  # a SampleReport has arrived


class ReturnsByView(BaseModel):
    full: float | None  # episodes acted entirely on the full view
    mixed: float | None
    partial: float | None  # episodes acted entirely on the partial view


class PolicyLag(BaseModel):
    """Versions behind the learner's policy of the samples it accepted in its last iteration."""

    mean: float | None  # sample-weighted; None before the first iteration
    max: int | None


class StatusResponse(BaseModel, Snapshot):
    """The aggregator's Snapshot as the API sends it: the same fields (pydantic reads them from the dataclass),
    with the phase's values and the two maps' keys spelled out for the schema."""

    phase: Literal["unknown", "waiting", "training", "done"]
    return_last40_by_view: ReturnsByView  # type: ignore[assignment]  # the typed form of the snapshot's map
    policy_lag: PolicyLag  # type: ignore[assignment]  # the typed form of the snapshot's map


class MetricsResponse(BaseModel):
    since: int
    last_iteration: int  # pass it as `since` next time
    records: list[dict[str, float | None]]  # metrics.jsonl records, each with iteration and time


class TimelinePoint(BaseModel):
    time: float
    global_samples: int
    iteration: int
    p_partial: float
    env_steps_per_s: float
    samples_per_s: float
    updates_per_s: float


class TimelineResponse(BaseModel):
    since: float
    last_time: float
    points: list[TimelinePoint]


class ControlResponse(BaseModel):
    accepted: Literal[True]
    run_id: str
    command: str
    args: dict[str, str | int | float | bool]
    issued_by: str
    time: float
