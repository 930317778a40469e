"""The app factory: routers, JSON errors, static files, the context the routers share."""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles
from fastapi_offline import FastAPIOffline
from starlette.exceptions import HTTPException as StarletteHTTPException

from pogrl.services.config.settings import RunConfig
from pogrl.services.roles.api.aggregator import StatusAggregator
from pogrl.services.roles.api.context import ApiContext, ApiError
from pogrl.services.roles.api.metrics import ApiMetrics
from pogrl.services.roles.api.routers import control, dashboard, health, prometheus, status
from pogrl.services.roles.api.schemas import ErrorResponse
from pogrl.services.roles.api.settings import ApiSettings, reads_need_token

_CODES = {400: "bad_request", 401: "unauthorized", 403: "forbidden", 404: "not_found", 405: "method_not_allowed",
          406: "not_acceptable", 415: "unsupported_media_type", 422: "validation"}


def _error(status: int, error: str, message: str, details: list[dict[str, Any]] | None = None,
           headers: dict[str, str] | None = None) -> JSONResponse:
    body = ErrorResponse(error=error, message=message, details=details or [])
    return JSONResponse(body.model_dump(mode="json"), status_code=status, headers=headers)


async def _api_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, ApiError)
    return _error(exc.status, exc.error, exc.message, headers=exc.headers)


async def _validation_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    details = [{"loc": [str(part) for part in e.get("loc", ())], "msg": str(e.get("msg", "")),
                "type": str(e.get("type", ""))} for e in exc.errors()]
    summary = "; ".join(f"{'.'.join(d['loc'])}: {d['msg']}" for d in details) or "invalid request"
    return _error(422, "validation", f"invalid request: {summary}", details)


async def _http_error(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, StarletteHTTPException)
    headers = dict(exc.headers) if exc.headers else None
    return _error(exc.status_code, _CODES.get(exc.status_code, "error"), str(exc.detail), headers=headers)


def build_context(
    config: RunConfig,
    publish: Callable[[str, bytes], None],
    *,
    settings: ApiSettings | None = None,
    token: str | None = None,
    lock: threading.Lock | None = None,
    ready: Callable[[], bool] | None = None,
) -> ApiContext:
    """The shared state of one app. `publish(key, payload)` sends reliably on the bus; `token` is resolved
    and checked already (settings.resolve_token); without one, control is refused."""
    settings = settings or ApiSettings()
    metrics = ApiMetrics()
    aggregator = StatusAggregator(
        config, actor_timeout_s=settings.actor_timeout_s, history=settings.history,
        timeline_interval_s=settings.timeline_interval_s, rate_window_s=settings.rate_window_s, observer=metrics)
    context = ApiContext(config, settings, token, aggregator, publish, metrics, lock or threading.Lock())
    if ready is not None:
        context.ready = ready
    return context


DOCS_ASSETS = "/docs-assets"  # Swagger UI and ReDoc, served from the fastapi-offline package


def create_app(context: ApiContext) -> FastAPI:
    """The FastAPI app over a context (one per app: its own Prometheus registry)."""
    context.metrics.attach(context.snapshot)
    app = FastAPIOffline(title="pogrl", version="1", summary="Status and control of a PO-GRL training run.",
                         docs_url="/docs", redoc_url="/redoc", static_url=DOCS_ASSETS)  # no CDN: works offline
    app.state.ctx = context
    app.add_exception_handler(ApiError, _api_error)
    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(StarletteHTTPException, _http_error)
    for module in (health, status, control, prometheus, dashboard):
        app.include_router(module.router)
    app.mount("/static", StaticFiles(directory=dashboard.STATIC_DIR), name="static")
    if reads_need_token(context.settings):
        _declare_read_security(app)
    return app


def _declare_read_security(app: FastAPI) -> None:
    """Off loopback, reads need the token too: say so in the schema."""
    base = app.openapi

    def openapi() -> dict[str, Any]:
        schema = base()
        for path, operations in schema.get("paths", {}).items():
            if path.startswith("/api/v1/") or path == "/metrics":
                for operation in operations.values():
                    operation.setdefault("security", [{"HTTPBearer": []}])
        schema.setdefault("components", {}).setdefault("securitySchemes", {})["HTTPBearer"] = {
            "type": "http", "scheme": "bearer"}
        return schema

    app.openapi = openapi  # type: ignore[method-assign]
