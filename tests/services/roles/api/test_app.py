"""The HTTP endpoints in process: status, metrics series, control, Prometheus, validation errors."""

from __future__ import annotations

import re

import pytest
from fastapi.testclient import TestClient
from prometheus_client.parser import text_string_to_metric_families

from pogrl.proto import Command, Decoder, Keys
from pogrl.services.config.settings import RunConfig
from pogrl.services.roles.api.app import build_context, create_app
from pogrl.services.roles.api.context import ApiContext
from pogrl.services.roles.api.settings import ApiSettings
from tests.services.roles.api.synthetic import feed_synthetic_run

from .conftest import TOKEN

AUTH = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture
def fed(config: RunConfig) -> tuple[TestClient, ApiContext, list[tuple[str, bytes]]]:
    """An app whose aggregator has seen 6 iterations of a synthetic run with 3 actors."""
    published: list[tuple[str, bytes]] = []
    context = build_context(config, lambda k, p: published.append((k, p)),
                            settings=ApiSettings(timeline_interval_s=0.0), token=TOKEN)
    feed_synthetic_run(context.aggregator, actors=3, steps=6)
    return TestClient(create_app(context)), context, published


def test_health_and_readiness(fed: tuple[TestClient, ApiContext, list[tuple[str, bytes]]]) -> None:
    client, context, _ = fed
    assert client.get("/healthz").json() == {"status": "ok"}
    assert client.get("/readyz").json() == {"ready": True, "bus": True, "scheduler_seen": True, "learner_seen": True}
    context.ready = lambda: False
    assert client.get("/readyz").status_code == 503


def test_status_has_every_field(fed: tuple[TestClient, ApiContext, list[tuple[str, bytes]]]) -> None:
    client, _, _ = fed
    body = client.get("/api/v1/status").json()
    for name in ("run_id", "task", "algo", "obs", "phase", "global_samples", "target_samples", "iteration",
                 "policy_version", "p_partial", "env_steps_per_s", "updates_per_s", "return_last40",
                 "return_last40_by_view", "rejected", "dropped", "duplicates", "policy_lag", "restarts", "actors"):
        assert name in body, name
    assert body["policy_lag"] == {"mean": 0.0, "max": 0}  # iteration 6: 6 % 3 == 0
    assert body["dropped"] == {"policy_lag": 2}
    assert body["restarts"] == 0
    assert body["global_samples"] == 6 * 256
    assert body["iteration"] == 6
    assert body["phase"] == "training"
    assert set(body["return_last40_by_view"]) == {"full", "mixed", "partial"}
    assert len(body["actors"]) == 3
    assert set(body["actors"][0]) >= {"id", "host", "pid", "alive", "last_seen", "policy_version", "steps",
                                      "restarts"}


def test_metrics_series_since(fed: tuple[TestClient, ApiContext, list[tuple[str, bytes]]]) -> None:
    client, _, _ = fed
    body = client.get("/api/v1/metrics").json()
    assert [r["iteration"] for r in body["records"]] == [1, 2, 3, 4, 5, 6]
    assert body["last_iteration"] == 6
    body = client.get("/api/v1/metrics", params={"since": 4, "limit": 1}).json()
    assert [r["iteration"] for r in body["records"]] == [5]
    assert body["last_iteration"] == 5
    assert client.get("/api/v1/metrics", params={"since": 6}).json() == {"since": 6, "last_iteration": 6,
                                                                         "records": []}
    assert len(client.get("/api/v1/timeline").json()["points"]) == 6


@pytest.mark.parametrize(("params", "where"), [({"since": -1}, "since"), ({"since": "soon"}, "since"),
                                               ({"limit": 0}, "limit")])
def test_bad_query_parameters_are_422_with_a_message(
        fed: tuple[TestClient, ApiContext, list[tuple[str, bytes]]], params: dict[str, object], where: str) -> None:
    client, _, _ = fed
    response = client.get("/api/v1/metrics", params=params)
    assert response.status_code == 422
    body = response.json()
    assert body["error"] == "validation"
    assert where in body["message"]
    assert body["details"][0]["loc"] == ["query", where]


@pytest.mark.parametrize("body", [
    {"command": "explode"},
    {},
    {"command": "pause", "extra": 1},
    {"command": "set_schedule"},
    {"command": "set_schedule", "n_mix": 0},
    {"command": "set_schedule", "n_mix": "many"},
    {"command": "set_schedule", "schedule": "full", "n_mix": 100},
    {"command": "set_schedule", "schedule": "sideways"},
    ["pause"],
])
def test_invalid_commands_are_422(fed: tuple[TestClient, ApiContext, list[tuple[str, bytes]]], body: object) -> None:
    client, _, published = fed
    response = client.post("/api/v1/control", json=body, headers=AUTH)
    assert response.status_code == 422, response.text
    assert response.json()["error"] == "validation"
    assert response.json()["message"].startswith("invalid request: ")
    assert not published


def test_malformed_json_is_422(fed: tuple[TestClient, ApiContext, list[tuple[str, bytes]]]) -> None:
    client, _, published = fed
    response = client.post("/api/v1/control", content=b"{not json", headers={**AUTH, "Content-Type":
                                                                                 "application/json"})
    assert response.status_code == 422
    assert not published


@pytest.mark.parametrize(("body", "args"), [
    ({"command": "pause"}, {}), ({"command": "resume"}, {}), ({"command": "checkpoint"}, {}),
    ({"command": "stop", "issued_by": "alice"}, {}),
    ({"command": "set_schedule", "n_mix": 2048}, {"n_mix": 2048}),
    ({"command": "set_schedule", "schedule": "partial"}, {"schedule": "partial"}),
    ({"command": "set_schedule", "schedule": "linear", "n_mix": 10}, {"schedule": "linear", "n_mix": 10}),
])
def test_commands_are_published_on_the_bus(fed: tuple[TestClient, ApiContext, list[tuple[str, bytes]]],
                                           body: dict[str, object], args: dict[str, object]) -> None:
    client, _, published = fed
    response = client.post("/api/v1/control", json=body, headers=AUTH)
    assert response.status_code == 202, response.text
    assert response.json()["args"] == args
    [(key, payload)] = published
    assert key == Keys("run").command
    command = Decoder(Command).decode(payload, "run")
    assert (command.command, command.args) == (body["command"], args)
    assert command.issued_by == ("api:alice" if "issued_by" in body else "api")


def test_unknown_paths_and_methods_are_json_errors(fed: tuple[TestClient, ApiContext, list[tuple[str, bytes]]]) -> None:
    client, _, _ = fed
    response = client.get("/api/v1/nothing")
    assert (response.status_code, response.json()["error"]) == (404, "not_found")
    response = client.get("/api/v1/control")
    assert (response.status_code, response.json()["error"]) == (405, "method_not_allowed")


def test_prometheus_exposition(fed: tuple[TestClient, ApiContext, list[tuple[str, bytes]]]) -> None:
    client, _, _ = fed
    response = client.get("/metrics")
    assert response.status_code == 200
    assert response.headers["content-type"].startswith("text/plain")
    samples = {(s.name, tuple(sorted(s.labels.items()))): s.value
               for family in text_string_to_metric_families(response.text) for s in family.samples}
    assert samples[("pogrl_samples_total", ())] == 6 * 256
    assert samples[("pogrl_updates_total", ())] == 6
    assert samples[("pogrl_p_partial", ())] == 6 * 256 / 4096
    assert samples[("pogrl_phase", (("phase", "training"),))] == 1
    assert ("pogrl_return_last40", (("view", "full"),)) in samples
    assert ("pogrl_return_last40", (("view", "all"),)) in samples
    assert samples[("pogrl_rejected_total", (("reason", "stale_weights"),))] == 3
    assert samples[("pogrl_dropped_total", (("reason", "policy_lag"),))] == 2
    assert samples[("pogrl_sample_policy_lag", (("stat", "max"),))] == 0
    assert samples[("pogrl_actors", (("state", "alive"),))] == 3
    assert samples[("pogrl_message_size_bytes_count", (("channel", "stats"),))] == 18
    assert samples[("pogrl_policy_lag_count", ())] == 18
    assert samples[("pogrl_weight_broadcast_seconds_count", ())] == 6
    assert all(name.startswith("pogrl_") for name, _ in samples)


def test_each_app_has_its_own_registry(config: RunConfig) -> None:
    a = create_app(build_context(config, lambda k, p: None))
    b = create_app(build_context(config, lambda k, p: None))  # would raise "Duplicated timeseries" if shared
    assert a.state.ctx.metrics.registry is not b.state.ctx.metrics.registry


def test_dashboard_files_are_served(fed: tuple[TestClient, ApiContext, list[tuple[str, bytes]]]) -> None:
    client, _, _ = fed
    page = client.get("/")
    assert page.status_code == 200
    assert "text/html" in page.headers["content-type"]
    assert "static/plot.js" in page.text
    assert "http" not in page.text.replace("http-equiv", "")
    for name in ("plot.js", "dashboard.js", "style.css"):
        assert client.get(f"/static/{name}").status_code == 200


@pytest.mark.parametrize("page", ["/docs", "/redoc"])
def test_the_api_docs_load_nothing_from_outside(fed: tuple[TestClient, ApiContext, list[tuple[str, bytes]]],
                                                page: str) -> None:
    client, _, _ = fed
    html = client.get(page)
    assert html.status_code == 200
    sources = re.findall(r'(?:src|href)="([^"]+)"', html.text) + re.findall(r"url: '([^']+)'", html.text)
    assert sources
    for source in sources:
        assert not source.startswith(("http:", "https:", "//")), source
        assert client.get(source).status_code == 200, source
