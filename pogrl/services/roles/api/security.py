"""Bearer-token checks: control always needs the token; reads only off loopback (or when configured)."""

from __future__ import annotations

import hmac
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from pogrl.services.roles.api.context import ApiContext, ApiError, get_ctx
from pogrl.services.roles.api.settings import TOKEN_ENV, reads_need_token

bearer = HTTPBearer(auto_error=False, description=f"The token from ${TOKEN_ENV} or api.token_file.")
Credentials = Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]
Ctx = Annotated[ApiContext, Depends(get_ctx)]

_CHALLENGE = {"WWW-Authenticate": 'Bearer realm="pogrl"'}


def _check(ctx: ApiContext, credentials: HTTPAuthorizationCredentials | None) -> None:
    if ctx.token is None:
        raise ApiError(403, "forbidden", f"control is disabled: the API has no token (set {TOKEN_ENV})")
    if credentials is None:
        raise ApiError(401, "unauthorized", "missing bearer token (Authorization: Bearer <token>)", _CHALLENGE)
    if not hmac.compare_digest(credentials.credentials.encode(), ctx.token.encode()):
        raise ApiError(401, "unauthorized", "invalid bearer token",
                       {"WWW-Authenticate": 'Bearer realm="pogrl", error="invalid_token"'})


def require_control(ctx: Ctx, credentials: Credentials) -> None:
    """Dependency of mutating endpoints."""
    _check(ctx, credentials)


def require_read(ctx: Ctx, request: Request) -> None:
    """Dependency of read endpoints: open unless reads need the token.

    It reads the header itself rather than through `bearer`, so the schema of an open API does not claim
    that reads need auth; create_app adds the requirement to the schema when they do."""
    if reads_need_token(ctx.settings):
        _check(ctx, _credentials(request.headers.get("Authorization")))


def _credentials(header: str | None) -> HTTPAuthorizationCredentials | None:
    scheme, _, value = (header or "").partition(" ")
    if scheme.lower() != "bearer" or not value.strip():
        return None
    return HTTPAuthorizationCredentials(scheme=scheme, credentials=value.strip())
