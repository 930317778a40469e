"""Security settings of the bus (`bus.security` in a run config): TLS, user/password, access control.

Plain data only; pogrl/services/zenoh_security.py turns them into Zenoh config inserts.
Secrets never live in the run config itself: it names files (mounted secrets), and the password
can also come from $POGRL_BUS_PASSWORD.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, model_validator

PASSWORD_ENV = "POGRL_BUS_PASSWORD"  # the password of bus.security.usrpwd.user, wins over password_file
USER_ENV = "POGRL_BUS_USER"  # overrides bus.security.usrpwd.user (one user per service, same run config)


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class TlsSettings(_Frozen):
    root_ca_certificate: Path  # the CA that signed the router's certificate (and the clients' under mtls)
    certificate: Path | None = None  # listeners: their server certificate; connectors under mtls: their own
    private_key: Path | None = None  # the key of `certificate`
    mtls: bool = False  # routers demand a client certificate signed by the CA
    verify_name_on_connect: bool = True  # a client checks that the router's certificate names the host it dials
    required: bool = True  # refuse to open a session on any endpoint that is not tls/ or quic/

    @model_validator(mode="after")
    def _pair(self) -> TlsSettings:
        if (self.certificate is None) != (self.private_key is None):
            raise ValueError("tls.certificate and tls.private_key go together")
        return self


class UserPassword(_Frozen):
    user: str | None = None  # the user this process authenticates as ($POGRL_BUS_USER wins)
    password_file: Path | None = None  # a file holding its password ($POGRL_BUS_PASSWORD wins)
    dictionary_file: Path | None = None  # listeners (routers): the accepted users, one `user:password` a line


class BusSecurity(_Frozen):
    tls: TlsSettings | None = None  # Zenoh's TLS transport (endpoints tls/HOST:PORT)
    usrpwd: UserPassword | None = None  # Zenoh's user/password authentication
    access_control: dict[str, Any] | None = None  # Zenoh's `access_control` object, applied by routers

    @property
    def enabled(self) -> bool:
        return self.tls is not None or self.usrpwd is not None or self.access_control is not None


RUN_MESSAGES = (
    "put", "delete", "declare_subscriber", "query", "reply", "declare_queryable",
    "liveliness_token", "liveliness_query", "declare_liveliness_subscriber",
)


def run_access_control(run_id: str, usernames: list[str], cert_common_names: list[str] | None = None) -> dict[str, Any]:
    """An access_control object: these users (or certificate names) may do everything under pogrl/RUN/**,
    everyone else nothing (default deny)."""
    subject: dict[str, Any] = {"id": "run-members"}
    if usernames:
        subject["usernames"] = list(usernames)
    if cert_common_names:
        subject["cert_common_names"] = list(cert_common_names)
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": [{"id": "run", "messages": list(RUN_MESSAGES), "flows": ["ingress", "egress"],
                   "permission": "allow", "key_exprs": [f"pogrl/{run_id}/**"]}],
        "subjects": [subject],
        "policies": [{"id": "run-members-may-use-the-run", "rules": ["run"], "subjects": ["run-members"]}],
    }
