"""Operator commands: validated, then published on the bus as a proto Command."""

from __future__ import annotations

import time
from typing import Annotated

from fastapi import APIRouter, Body, Depends

from pogrl.proto import PROTOCOL_MAJOR, Command, Keys, encode
from pogrl.services.roles.api.schemas import (
    ControlRequest,
    ControlResponse,
    SetScheduleRequest,
    error_responses,
)
from pogrl.services.roles.api.security import Ctx, require_control

_ERRORS = error_responses(400, 401, 403, 422)
router = APIRouter(prefix="/api/v1", tags=["control"], responses=_ERRORS)


@router.post("/control", response_model=ControlResponse, status_code=202, dependencies=[Depends(require_control)])
def control(ctx: Ctx, request: Annotated[ControlRequest, Body()]) -> ControlResponse:
    """Publish a Command: the scheduler pauses, resumes, stops and takes set_schedule (from the learner's next
    iteration, broadcast to the learner); checkpoint and stop go to the learner too."""
    args: dict[str, str | int | float | bool] = {}
    if isinstance(request, SetScheduleRequest):
        if request.n_mix is not None:
            args["n_mix"] = request.n_mix
        if request.schedule is not None:
            args["schedule"] = request.schedule
    issued_by = f"api:{request.issued_by}" if request.issued_by else "api"
    command = Command(v=PROTOCOL_MAJOR, run_id=ctx.config.run_id, command=request.command, args=args,
                      issued_by=issued_by)
    ctx.publish(Keys(ctx.config.run_id).command, encode(command))
    return ControlResponse(accepted=True, run_id=ctx.config.run_id, command=request.command, args=args,
                           issued_by=issued_by, time=time.time())
