"""Liveness and readiness (compose healthchecks, orchestrators)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse

from pogrl.services.roles.api.schemas import HealthResponse, ReadyResponse
from pogrl.services.roles.api.security import Ctx

router = APIRouter(tags=["health"])


@router.get("/healthz", response_model=HealthResponse)
def healthz() -> HealthResponse:
    """The process serves requests."""
    return HealthResponse(status="ok")


@router.get("/readyz", response_model=ReadyResponse, responses={503: {"model": ReadyResponse}})
def readyz(ctx: Ctx) -> JSONResponse:
    """Ready once the bus subscriptions are in place (503 before)."""
    with ctx.lock:
        body = ReadyResponse(ready=ctx.ready(), bus=ctx.ready(), scheduler_seen=ctx.aggregator.mixing is not None,
                             learner_seen=ctx.aggregator.report is not None)
    return JSONResponse(body.model_dump(), status_code=200 if body.ready else 503)
