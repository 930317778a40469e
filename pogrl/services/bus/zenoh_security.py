"""Pure functions: bus security settings -> the (key, JSON5 value) inserts zenoh_config() applies.

Verified against eclipse-zenoh 1.10 (tests/services/bus/test_zenoh_security.py opens real sessions):
  transport/link/tls/{root_ca_certificate, listen_certificate, listen_private_key,
                      connect_certificate, connect_private_key, enable_mtls, verify_name_on_connect}
  transport/auth/usrpwd/{user, password, dictionary_file}
  access_control/{enabled, default_permission, rules, subjects, policies}
(and, for the per-role access control of bus_security.role_access_control, tests/services/bus/test_role_acl.py).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pogrl.services.bus.security import PASSWORD_ENV, USER_ENV, BusSecurity, parse_credentials
from pogrl.services.config.settings import BusSettings

TLS_SCHEMES = ("tls/", "quic/")


class BusSecurityError(ValueError):
    """Security settings that cannot be applied (the message says which and why)."""


def check_endpoints(security: BusSecurity, endpoints: list[str]) -> None:
    """With TLS required, every endpoint must be tls/ (or quic/): plain TCP is refused before it is tried."""
    if security.tls is None or not security.tls.required:
        return
    plain = [e for e in endpoints if not e.startswith(TLS_SCHEMES)]
    if plain:
        raise BusSecurityError(f"bus.security.tls.required: {', '.join(plain)} is not a tls/ endpoint")


def _read(path: Path, what: str) -> str:
    try:
        return path.read_text()
    except OSError as error:
        raise BusSecurityError(f"cannot read bus.security.{what}: {error}") from error


def _password(security: BusSecurity, user: str, env: Mapping[str, str]) -> str:
    """The user's password: $POGRL_BUS_PASSWORD, else password_file, else the user's line of credentials_file."""
    usrpwd = security.usrpwd
    if env.get(PASSWORD_ENV):
        return env[PASSWORD_ENV]
    if usrpwd is not None and usrpwd.password_file is not None:
        return _read(usrpwd.password_file, "usrpwd.password_file").strip()
    if usrpwd is not None and usrpwd.credentials_file is not None:
        path = usrpwd.credentials_file
        try:
            credentials = parse_credentials(_read(path, "usrpwd.credentials_file"), str(path))
        except ValueError as error:
            raise BusSecurityError(f"bus.security.usrpwd.credentials_file: {error}") from error
        if user not in credentials:
            raise BusSecurityError(f"bus user {user!r} has no line in {path} (made for other users; see "
                                   "`pogrl secrets init --actors/--robot`)")
        return credentials[user]
    return ""


def resolve_password(security: BusSecurity, environ: Mapping[str, str] | None = None) -> tuple[str, str] | None:
    """(user, password) this process authenticates with, or None when it has no user."""
    env = os.environ if environ is None else environ
    usrpwd = security.usrpwd
    user = env.get(USER_ENV) or (usrpwd.user if usrpwd else None)
    if not user:
        if usrpwd is not None and (usrpwd.credentials_file is not None or usrpwd.password_file is not None):
            raise BusSecurityError(f"bus.security.usrpwd: this process has no user (set {USER_ENV})")
        return None
    if ":" in user:
        raise BusSecurityError(f"bus user {user!r} must not contain ':'")
    password = _password(security, user, env)
    if not password:
        raise BusSecurityError(f"bus user {user!r} has no password (set {PASSWORD_ENV}, usrpwd.password_file "
                               "or usrpwd.credentials_file)")
    return user, password


def access_control(security: BusSecurity) -> dict[str, Any] | None:
    """The router's access_control object: inline, or read from access_control_file."""
    if security.access_control_file is None:
        return security.access_control
    path = security.access_control_file
    try:
        value = json.loads(_read(path, "access_control_file"))
    except json.JSONDecodeError as error:
        raise BusSecurityError(f"bus.security.access_control_file {path} is not JSON: {error}") from error
    if not isinstance(value, dict):
        raise BusSecurityError(f"bus.security.access_control_file {path} must hold a JSON object")
    return value


def security_values(settings: BusSettings, environ: Mapping[str, str] | None = None) -> dict[str, Any]:
    """Zenoh config key -> value for these settings. Listener parts (server certificate, the user
    dictionary, access control) go to sessions that listen or route; client parts to sessions that connect."""
    security = settings.security
    check_endpoints(security, [*settings.listen, *settings.connect])
    listens = bool(settings.listen) or settings.mode == "router"
    connects = bool(settings.connect)
    values: dict[str, Any] = {}
    tls = security.tls
    if tls is not None:
        prefix = "transport/link/tls/"
        values[prefix + "root_ca_certificate"] = str(tls.root_ca_certificate)
        values[prefix + "enable_mtls"] = tls.mtls
        values[prefix + "verify_name_on_connect"] = tls.verify_name_on_connect
        if tls.certificate is not None and tls.private_key is not None:
            if listens:
                values[prefix + "listen_certificate"] = str(tls.certificate)
                values[prefix + "listen_private_key"] = str(tls.private_key)
            if connects and tls.mtls:
                values[prefix + "connect_certificate"] = str(tls.certificate)
                values[prefix + "connect_private_key"] = str(tls.private_key)
        elif listens and settings.listen:
            raise BusSecurityError("bus.security.tls: a listening session needs certificate and private_key")
        elif connects and tls.mtls:
            raise BusSecurityError("bus.security.tls.mtls: a connecting session needs certificate and private_key")
    credentials = resolve_password(security, environ) if connects else None
    if credentials is not None:
        values["transport/auth/usrpwd/user"], values["transport/auth/usrpwd/password"] = credentials
    if security.usrpwd is not None and security.usrpwd.dictionary_file is not None and listens:
        values["transport/auth/usrpwd/dictionary_file"] = str(security.usrpwd.dictionary_file)
    if settings.mode == "router":
        acl = access_control(security)
        if acl is not None:
            values["access_control"] = acl
    return values


def security_inserts(settings: BusSettings, environ: Mapping[str, str] | None = None) -> list[tuple[str, str]]:
    """The same as security_values, as (key, JSON5 text) pairs for zenoh.Config.insert_json5."""
    return [(key, json.dumps(value)) for key, value in security_values(settings, environ).items()]
