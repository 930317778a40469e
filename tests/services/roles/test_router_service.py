"""A router asked to listen beyond loopback on an open bus refuses to start (exit 2, one line) unless told
--insecure, and then warns on every start."""

from __future__ import annotations

import logging
import threading
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from pogrl.services.bus.security import BusSecurity, TlsSettings, UserPassword, role_access_control
from pogrl.services.roles import router_service
from pogrl.services.roles.router_service import InsecureRouterError, check_router, exposed

SECURED = BusSecurity(usrpwd=UserPassword(dictionary_file=Path("users")),
                      access_control=role_access_control("run", ["actor-0"]))


def test_loopback_endpoints_are_not_exposed() -> None:
    local = ["tcp/127.0.0.1:7447", "tcp/127.3.4.5:1", "tcp/localhost:7447", "tcp/[::1]:7447", "tls/127.0.0.1:7447",
             "udp/127.0.0.1:7447#iface=lo", "unixsock-stream//tmp/pogrl.sock"]
    assert exposed(local) == []
    remote = ["tcp/0.0.0.0:7447", "tcp/[::]:7447", "tls/10.0.0.5:7447", "tcp/router:7447", "quic/192.168.1.2:7447"]
    assert exposed([*local, *remote]) == remote


def test_an_exposed_router_needs_authentication_and_access_control() -> None:
    assert check_router(["tcp/127.0.0.1:7447"], BusSecurity()) is None
    tls = TlsSettings(root_ca_certificate=Path("ca.pem"), certificate=Path("r.pem"), private_key=Path("r.key"))
    assert check_router(["tls/0.0.0.0:7447"], SECURED.model_copy(update={"tls": tls})) is None
    assert "without TLS" in (check_router(["tcp/0.0.0.0:7447"], SECURED) or "")  # starts, but says so
    with pytest.raises(InsecureRouterError, match=r"tcp/0\.0\.0\.0:7447.*authentication.*access control"):
        check_router(["tcp/0.0.0.0:7447"], BusSecurity())
    no_acl = SECURED.model_copy(update={"access_control": None})
    with pytest.raises(InsecureRouterError, match="without access control"):
        check_router(["tcp/0.0.0.0:7447"], no_acl)
    warning = check_router(["tcp/0.0.0.0:7447"], BusSecurity(), insecure=True)
    assert warning is not None
    assert warning.startswith("INSECURE:")


def test_the_router_command_refuses_in_one_line_with_exit_2() -> None:
    from pogrl.cli.main import app

    result = CliRunner().invoke(app, ["router", "--listen", "tcp/0.0.0.0:7447"])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("refusing to start: the router listens beyond loopback (tcp/0.0.0.0:7447)")
    assert "--insecure" in lines[0]


def test_insecure_warns_on_every_start(monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture) -> None:
    opened: list[Any] = []

    class FakeBus:  # no socket: this test only looks at what the router says before it opens one
        def __init__(self, settings: Any) -> None:
            opened.append(settings)

        def close(self) -> None:
            pass

    monkeypatch.setattr(router_service, "ZenohBus", FakeBus)
    stop = threading.Event()
    stop.set()
    with caplog.at_level(logging.WARNING, logger="pogrl"):
        for _ in range(2):
            router_service.run_router(["tcp/0.0.0.0:7447"], stop, BusSecurity(), insecure=True)
    assert [r.getMessage().startswith("INSECURE:") for r in caplog.records] == [True, True]
    assert len(opened) == 2
    with pytest.raises(InsecureRouterError):
        router_service.run_router(["tcp/0.0.0.0:7447"], stop, BusSecurity())
    assert len(opened) == 2  # refused before opening anything
