"""The API process: the bus feed on one thread, uvicorn on another, both stopped by one event."""

from __future__ import annotations

import threading
import time
from typing import Any

import uvicorn

from pogrl.core import Bus
from pogrl.services.config.settings import RunConfig
from pogrl.services.roles.api.app import build_context, create_app
from pogrl.services.roles.api.context import ApiContext
from pogrl.services.roles.api.feed import BusFeed
from pogrl.services.roles.api.settings import ApiSettings, check_bind, resolve_token

START_TIMEOUT_S = 10.0


class HttpServer:
    """uvicorn on a thread of its own (no signal handlers: the process's stop event rules)."""

    def __init__(self, app: Any, host: str, port: int) -> None:
        self.server = uvicorn.Server(uvicorn.Config(app, host=host, port=port, log_level="warning",
                                                    lifespan="off", access_log=False))
        self._thread = threading.Thread(target=self.server.run, name="api-http", daemon=True)
        self.host = host

    def start(self) -> None:
        self._thread.start()
        deadline = time.monotonic() + START_TIMEOUT_S
        while not self.server.started:
            if not self._thread.is_alive():
                raise RuntimeError(f"the API server did not start on {self.host} (port in use?)")
            if time.monotonic() > deadline:
                raise RuntimeError("the API server did not start in time")
            self._thread.join(0.01)

    @property
    def port(self) -> int:
        return int(self.server.servers[0].sockets[0].getsockname()[1])

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}"

    def stop(self) -> None:
        self.server.should_exit = True
        if self._thread.is_alive():
            self._thread.join()


class ApiService:
    """`pogrl api`: refuses unsafe settings before touching the network."""

    def __init__(self, bus: Bus, config: RunConfig, settings: ApiSettings, token: str | None = None,
                 *, resolve: bool = True) -> None:
        if resolve and token is None:
            token = resolve_token(settings)
        check_bind(settings.host, token)
        self.bus, self.config, self.settings = bus, config, settings
        self.context: ApiContext = build_context(
            config, lambda key, payload: bus.publish(key, payload, reliable=True),
            settings=settings, token=token)
        self.feed = BusFeed(bus, self.context.aggregator)
        self.context.lock = self.feed.lock
        self.context.ready = self.feed.ready.is_set
        self.app = create_app(self.context)
        self.http: HttpServer | None = None

    def start(self) -> str:
        """Start the feed and the HTTP server; the URL served."""
        self.feed.start()
        self.http = HttpServer(self.app, self.settings.host, self.settings.port)
        try:
            self.http.start()
        except BaseException:
            self.feed.stop()
            raise
        return self.http.url

    def stop(self) -> None:
        if self.http is not None:
            self.http.stop()
            self.http = None
        self.feed.stop()

    def run(self, stop: threading.Event, on_start: Any = None) -> None:
        url = self.start()
        if on_start is not None:
            on_start(url)
        try:
            stop.wait()
        finally:
            self.stop()
