"""The API's settings and its security rules: where the token comes from, which binds are allowed."""

from __future__ import annotations

import ipaddress
import os
from collections.abc import Mapping
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field

TOKEN_ENV = "POGRL_API_TOKEN"
MIN_TOKEN_LENGTH = 16
PLACEHOLDER_TOKENS = frozenset(
    {"changeme", "change-me", "change_me", "changethis", "secret", "password", "token", "admin", "test",
     "example", "default", "xxx", "todo", "replaceme", "your-token-here", "api-token"}
)


class ApiSettings(BaseModel):
    """The `api:` section of a run config."""

    model_config = ConfigDict(frozen=True, extra="forbid", use_attribute_docstrings=True)

    host: str = "127.0.0.1"
    """Bind address; a non-loopback one needs a token."""
    port: int = Field(8000, ge=0, le=65535)
    """Port to serve on; 0: an ephemeral port."""
    token_file: Path | None = None
    """A file holding the bearer token (POGRL_API_TOKEN wins over it)."""
    read_requires_token: bool | None = None
    """Whether the read endpoints need the token too; None: only when the API is bound to a
    non-loopback address."""
    actor_timeout_s: float = Field(5.0, gt=0)
    """An actor without a liveliness token is alive this long after Stats."""
    timeline_interval_s: float = Field(1.0, ge=0)
    """At most one dashboard timeline point per interval."""
    history: int = Field(20_000, ge=10)
    """Metrics records and timeline points kept in memory."""
    rate_window_s: float = Field(10.0, gt=0)
    """Window of the throughput rates."""


class SecurityError(ValueError):
    """A token or bind setting the service refuses to start with."""


def check_token(token: str) -> str:
    """The token itself, or SecurityError when it is a placeholder or too short to be a secret."""
    stripped = token.strip()
    if stripped.lower() in PLACEHOLDER_TOKENS:
        raise SecurityError(f"the API token is the placeholder {stripped!r}; set a real secret")
    if len(stripped) < MIN_TOKEN_LENGTH or any(c.isspace() for c in stripped):
        raise SecurityError(f"the API token must be at least {MIN_TOKEN_LENGTH} characters without spaces")
    return stripped


def resolve_token(settings: ApiSettings, environ: Mapping[str, str] | None = None) -> str | None:
    """The bearer token: $POGRL_API_TOKEN, else the token file; None when neither is set."""
    env = os.environ if environ is None else environ
    value = env.get(TOKEN_ENV, "")
    if value.strip():
        return check_token(value)
    if settings.token_file is not None:
        try:
            return check_token(settings.token_file.read_text())
        except OSError as error:
            raise SecurityError(f"cannot read the API token file {settings.token_file}: {error}") from error
    return None


def is_loopback(host: str) -> bool:
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False  # a host name other than localhost may resolve anywhere


def check_bind(host: str, token: str | None) -> None:
    """Refuse to listen beyond loopback without a token."""
    if not is_loopback(host) and token is None:
        raise SecurityError(
            f"refusing to bind the API to {host}, a non-loopback address, without a token "
            f"(set {TOKEN_ENV} or api.token_file)"
        )


def reads_need_token(settings: ApiSettings) -> bool:
    if settings.read_requires_token is not None:
        return settings.read_requires_token
    return not is_loopback(settings.host)
