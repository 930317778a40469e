"""The run's status, the learner's time series and the dashboard's timeline."""

from __future__ import annotations

import dataclasses
from typing import Annotated

from fastapi import APIRouter, Depends, Query

from pogrl.services.roles.api.schemas import MetricsResponse, StatusResponse, TimelineResponse, error_responses
from pogrl.services.roles.api.security import Ctx, require_read

_AUTH = error_responses(401, 403, 422)
router = APIRouter(prefix="/api/v1", tags=["status"], dependencies=[Depends(require_read)], responses=_AUTH)

MAX_LIMIT = 10_000


@router.get("/status", response_model=StatusResponse)
def status(ctx: Ctx) -> StatusResponse:
    """Counters, mixing, returns (overall and by view), rejections and actors, as the bus shows them."""
    return StatusResponse.model_validate(dataclasses.asdict(ctx.snapshot()))


@router.get("/metrics", response_model=MetricsResponse)
def metrics(
    ctx: Ctx,
    since: Annotated[int, Query(ge=0, le=2**53, description="Only records of iterations after this one.")] = 0,
    limit: Annotated[int, Query(ge=1, le=MAX_LIMIT, description="At most this many records.")] = MAX_LIMIT,
) -> MetricsResponse:
    """The learner's per-iteration records (what metrics.jsonl holds), oldest first."""
    with ctx.lock:
        records = ctx.aggregator.metrics_since(since, limit)
    last = int(records[-1]["iteration"]) if records else since
    return MetricsResponse(since=since, last_iteration=last, records=records)


@router.get("/timeline", response_model=TimelineResponse)
def timeline(
    ctx: Ctx,
    since: Annotated[float, Query(ge=0, le=1e12, description="Only points after this time (epoch seconds).")] = 0,
    limit: Annotated[int, Query(ge=1, le=MAX_LIMIT)] = MAX_LIMIT,
) -> TimelineResponse:
    """Samples, p_partial and throughput over time, one point per scheduler broadcast at most every second."""
    with ctx.lock:
        points = ctx.aggregator.timeline_since(since, limit)
    return TimelineResponse(since=since, last_time=points[-1]["time"] if points else since, points=points)
