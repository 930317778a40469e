"""The status/control HTTP service: FastAPI app, bus-fed status aggregator, Prometheus metrics, dashboard.

Modules: settings (ApiSettings, token and bind rules), aggregator (pure status logic), feed (the bus
thread that drives it), metrics (Prometheus), schemas (request/response models), security (bearer
token), routers/ (one per resource), app (the factory), server (uvicorn on a thread, ApiService).
"""
