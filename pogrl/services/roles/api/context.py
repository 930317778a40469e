"""What every router needs, held by the app (app.state.ctx), and the error type they raise."""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field

from fastapi import Request

from pogrl.services.config.settings import RunConfig
from pogrl.services.roles.api.aggregator import Snapshot, StatusAggregator
from pogrl.services.roles.api.metrics import ApiMetrics
from pogrl.services.roles.api.settings import ApiSettings


class ApiError(Exception):
    """Becomes a JSON ErrorResponse."""

    def __init__(self, status: int, error: str, message: str, headers: dict[str, str] | None = None) -> None:
        super().__init__(message)
        self.status, self.error, self.message, self.headers = status, error, message, headers


@dataclass
class ApiContext:
    config: RunConfig
    settings: ApiSettings
    token: str | None  # None: control is disabled
    aggregator: StatusAggregator
    publish: Callable[[str, bytes], None]  # reliable publish on the bus
    metrics: ApiMetrics
    lock: threading.Lock = field(default_factory=threading.Lock)  # guards the aggregator
    ready: Callable[[], bool] = lambda: True

    def snapshot(self) -> Snapshot:
        with self.lock:
            return self.aggregator.snapshot()


def get_ctx(request: Request) -> ApiContext:
    ctx: ApiContext = request.app.state.ctx
    return ctx
