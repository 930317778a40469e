"""Token and bind rules: placeholders refused, non-loopback binds need a token, reads open on loopback."""

from __future__ import annotations

from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import RunConfig
from pogrl.services.roles.api.app import build_context, create_app
from pogrl.services.roles.api.server import ApiService
from pogrl.services.roles.api.settings import (
    TOKEN_ENV,
    ApiSettings,
    SecurityError,
    check_bind,
    check_token,
    is_loopback,
    reads_need_token,
    resolve_token,
)

from .conftest import TOKEN


@pytest.mark.parametrize("token", ["changeme", "  CHANGEME\n", "secret", "password", "short", "has a space in it!!"])
def test_placeholder_and_weak_tokens_are_refused(token: str) -> None:
    with pytest.raises(SecurityError):
        check_token(token)


def test_token_from_environment_wins_over_the_file(tmp_path: Path) -> None:
    file = tmp_path / "token"
    file.write_text(TOKEN[::-1] + "\n")
    settings = ApiSettings(token_file=file)
    assert resolve_token(settings, {}) == TOKEN[::-1]
    assert resolve_token(settings, {TOKEN_ENV: TOKEN}) == TOKEN
    assert resolve_token(ApiSettings(), {}) is None
    with pytest.raises(SecurityError, match="placeholder"):
        resolve_token(ApiSettings(), {TOKEN_ENV: "changeme"})
    with pytest.raises(SecurityError, match="cannot read"):
        resolve_token(ApiSettings(token_file=tmp_path / "missing"), {})


@pytest.mark.parametrize(("host", "loopback"), [("127.0.0.1", True), ("127.0.0.53", True), ("::1", True),
                                                ("localhost", True), ("0.0.0.0", False), ("10.1.2.3", False),
                                                ("example.org", False), ("::", False)])
def test_loopback_detection(host: str, loopback: bool) -> None:
    assert is_loopback(host) is loopback
    assert reads_need_token(ApiSettings(host=host)) is not loopback


def test_the_service_refuses_a_non_loopback_bind_without_a_token(config: RunConfig) -> None:
    check_bind("0.0.0.0", TOKEN)
    with pytest.raises(SecurityError, match="non-loopback"):
        check_bind("0.0.0.0", None)
    bus = MemoryBus(MemoryHub())
    with pytest.raises(SecurityError, match="non-loopback"):
        ApiService(bus, config, ApiSettings(host="0.0.0.0", port=0), resolve=False)
    bus.close()


def _client(config: RunConfig, token: str | None, **settings: object) -> tuple[TestClient, list[tuple[str, bytes]]]:
    published: list[tuple[str, bytes]] = []
    context = build_context(config, lambda k, p: published.append((k, p)),
                            settings=ApiSettings.model_validate(settings), token=token)
    return TestClient(create_app(context)), published


def test_control_without_a_configured_token_is_forbidden(config: RunConfig) -> None:
    client, published = _client(config, None)
    response = client.post("/api/v1/control", json={"command": "pause"}, headers={"Authorization": "Bearer x"})
    assert response.status_code == 403
    assert response.json()["error"] == "forbidden"
    assert "no token" in response.json()["message"]
    assert not published


@pytest.mark.parametrize("headers", [{}, {"Authorization": "Basic dXNlcjpwYXNz"}, {"Authorization": "Bearer"}])
def test_control_without_credentials_is_unauthorized(config: RunConfig, headers: dict[str, str]) -> None:
    client, published = _client(config, TOKEN)
    response = client.post("/api/v1/control", json={"command": "pause"}, headers=headers)
    assert response.status_code == 401
    assert response.headers["www-authenticate"].startswith("Bearer")
    assert response.json() == {"error": "unauthorized", "message": response.json()["message"], "details": []}
    assert not published


def test_control_with_a_wrong_token_is_unauthorized(config: RunConfig) -> None:
    client, published = _client(config, TOKEN)
    response = client.post("/api/v1/control", json={"command": "pause"},
                           headers={"Authorization": f"Bearer {TOKEN}x"})
    assert response.status_code == 401
    assert 'error="invalid_token"' in response.headers["www-authenticate"]
    assert not published


def test_reads_are_open_on_loopback_and_need_the_token_elsewhere(config: RunConfig) -> None:
    open_client, _ = _client(config, TOKEN)
    assert open_client.get("/api/v1/status").status_code == 200
    closed, _ = _client(config, TOKEN, host="0.0.0.0")
    for path in ("/api/v1/status", "/api/v1/metrics", "/api/v1/timeline", "/metrics"):
        assert closed.get(path).status_code == 401
        assert closed.get(path, headers={"Authorization": f"Bearer {TOKEN}"}).status_code == 200
    assert closed.get("/healthz").status_code == 200  # probes stay open
