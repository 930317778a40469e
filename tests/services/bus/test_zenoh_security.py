"""Bus security: the pure settings -> Zenoh inserts mapping, the example files, and real Zenoh sessions on
loopback (TLS, user/password, access control) with certificates generated at test time (openssl)."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import yaml
import zenoh

from pogrl.services.bus.security import BusSecurity, TlsSettings, UserPassword, role_access_control
from pogrl.services.bus.zenoh_bus import ZenohBus, zenoh_config
from pogrl.services.bus.zenoh_security import BusSecurityError, security_inserts, security_values
from pogrl.services.config.settings import BusSettings, build_config

DEPLOY = Path(__file__).resolve().parents[3] / "deploy"
REFUSE_S = 1.0  # connect timeout of sessions that must be refused
DEADLINE_S = 10.0
RUN = "secure"
KEY = f"pogrl/{RUN}/chunk/actor-0"


# -- certificates -------------------------------------------------------------------------------------------

def _openssl(*args: str) -> None:
    subprocess.run(["openssl", *args], check=True, capture_output=True)


def _ca(directory: Path, name: str) -> None:
    _openssl("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes", "-days", "1",
             "-keyout", str(directory / f"{name}.key"), "-out", str(directory / f"{name}.pem"), "-subj", f"/CN={name}",
             "-addext", "basicConstraints=critical,CA:TRUE", "-addext", "keyUsage=critical,keyCertSign,cRLSign")


def _leaf(directory: Path, ca: str, name: str) -> None:
    key, csr, ext = directory / f"{name}.key", directory / f"{name}.csr", directory / f"{name}.ext"
    _openssl("req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes", "-keyout", str(key),
             "-out", str(csr), "-subj", f"/CN={name}")
    ext.write_text("subjectAltName=DNS:localhost,IP:127.0.0.1\nbasicConstraints=critical,CA:FALSE\n")
    _openssl("x509", "-req", "-in", str(csr), "-CA", str(directory / f"{ca}.pem"), "-CAkey",
             str(directory / f"{ca}.key"), "-CAcreateserial", "-days", "1", "-out", str(directory / f"{name}.pem"),
             "-extfile", str(ext))


@pytest.fixture(scope="module")
def certs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if shutil.which("openssl") is None:
        pytest.skip("openssl is not installed: cannot generate test certificates")
    directory = tmp_path_factory.mktemp("certs")
    _ca(directory, "ca")
    _ca(directory, "other-ca")
    _leaf(directory, "ca", "router")
    _leaf(directory, "ca", "client")
    return directory


# -- sessions -----------------------------------------------------------------------------------------------

@pytest.fixture
def sessions() -> Iterator[list[ZenohBus]]:
    opened: list[ZenohBus] = []
    yield opened
    for bus in reversed(opened):
        bus.close()


def _open(opened: list[ZenohBus], settings: BusSettings) -> ZenohBus:
    bus = ZenohBus(settings)
    opened.append(bus)
    return bus


def _client(endpoint: str, security: BusSecurity, timeout: float = DEADLINE_S) -> BusSettings:
    return BusSettings(mode="client", connect=[endpoint], connect_timeout_s=timeout, security=security)


def _exchange(publisher: ZenohBus, subscriber: ZenohBus, key: str = KEY, payload: bytes = b"hello") -> bool:
    """Publish until the subscriber receives (subscriptions are declared asynchronously)."""
    subscription = subscriber.subscribe(key)
    deadline = time.monotonic() + DEADLINE_S
    while time.monotonic() < deadline:
        publisher.publish(key, payload, reliable=True)
        sample = subscription.inbox.get(timeout=0.05)
        if sample is not None:
            return sample.payload == payload
    return False


def _refused(opened: list[ZenohBus], settings: BusSettings) -> None:
    with pytest.raises(zenoh.ZError):
        _open(opened, settings)


# -- pure mapping -------------------------------------------------------------------------------------------

def test_no_security_adds_nothing() -> None:
    assert security_inserts(BusSettings(mode="client", connect=["tcp/127.0.0.1:7447"])) == []
    assert not BusSecurity().enabled


def test_tls_required_refuses_plain_endpoints_before_any_network() -> None:
    security = BusSecurity(tls=TlsSettings(root_ca_certificate=Path("ca.pem")))
    with pytest.raises(BusSecurityError, match=re.escape("tcp/127.0.0.1:7447 is not a tls/ endpoint")):
        zenoh_config(BusSettings(mode="client", connect=["tcp/127.0.0.1:7447"], security=security))
    relaxed = BusSecurity(tls=TlsSettings(root_ca_certificate=Path("ca.pem"), required=False))
    assert security_values(BusSettings(mode="client", connect=["tcp/127.0.0.1:7447"], security=relaxed))


def test_listener_and_connector_parts_go_to_the_right_sessions() -> None:
    tls = TlsSettings(root_ca_certificate=Path("ca.pem"), certificate=Path("r.pem"), private_key=Path("r.key"))
    security = BusSecurity(tls=tls, usrpwd=UserPassword(user="pogrl", dictionary_file=Path("users.txt")),
                           access_control=role_access_control(RUN, ["actor-0"]))
    env = {"POGRL_BUS_PASSWORD": "pw-from-env"}
    router = security_values(BusSettings(mode="router", listen=["tls/0.0.0.0:7447"], security=security), env)
    client = security_values(BusSettings(mode="client", connect=["tls/r:7447"], security=security), env)
    assert router["transport/link/tls/listen_certificate"] == "r.pem"
    assert router["transport/auth/usrpwd/dictionary_file"] == "users.txt"
    assert {"id": "actor:actor-0", "usernames": ["actor-0"]} in router["access_control"]["subjects"]
    assert "transport/auth/usrpwd/user" not in router  # a router that dials nobody needs no password
    assert client["transport/auth/usrpwd/user"] == "pogrl"
    assert client["transport/auth/usrpwd/password"] == "pw-from-env"
    assert not {"access_control", "transport/link/tls/listen_certificate", "transport/link/tls/connect_certificate",
                "transport/auth/usrpwd/dictionary_file"} & set(client)
    mtls = security.model_copy(update={"tls": tls.model_copy(update={"mtls": True})})
    assert security_values(BusSettings(mode="client", connect=["tls/r:7447"], security=mtls), env)[
        "transport/link/tls/connect_certificate"] == "r.pem"


def test_password_sources(tmp_path: Path) -> None:
    password_file = tmp_path / "password"
    password_file.write_text("pw-from-file\n")
    security = BusSecurity(usrpwd=UserPassword(user="pogrl", password_file=password_file))
    client = BusSettings(mode="client", connect=["tcp/127.0.0.1:7447"], security=security)
    assert security_values(client, {})["transport/auth/usrpwd/password"] == "pw-from-file"
    values = security_values(client, {"POGRL_BUS_USER": "actor", "POGRL_BUS_PASSWORD": "pw-env"})
    assert (values["transport/auth/usrpwd/user"], values["transport/auth/usrpwd/password"]) == ("actor", "pw-env")
    bare = client.model_copy(update={"security": BusSecurity(usrpwd=UserPassword(user="pogrl"))})
    with pytest.raises(BusSecurityError, match="has no password"):
        security_values(bare, {})


def test_run_config_carries_security_and_rejects_unknown_keys() -> None:
    config = build_config({"bus": {"security": {"usrpwd": {"user": "pogrl"}}}})
    assert config.bus.security.usrpwd is not None
    with pytest.raises(ValueError, match="tls"):
        build_config({"bus": {"security": {"tls": {"root_ca_certificate": "ca.pem", "certificate": "c.pem"}}}})
    with pytest.raises(ValueError, match=re.escape("bus.security.bogus")):
        build_config({"bus": {"security": {"bogus": 1}}})


def test_credentials_file_gives_each_user_its_own_line(tmp_path: Path) -> None:
    credentials = tmp_path / "actors"
    credentials.write_text("# the actors of run secure\nactor-0:pw-actor-0\nactor-1:pw-actor-1\n")
    security = BusSecurity(usrpwd=UserPassword(credentials_file=credentials))
    client = BusSettings(mode="client", connect=["tcp/127.0.0.1:7447"], security=security.as_user("actor-1"))
    assert security_values(client, {})["transport/auth/usrpwd/password"] == "pw-actor-1"
    as_env = security_values(client, {"POGRL_BUS_USER": "actor-0"})  # $POGRL_BUS_USER wins over the role's
    assert (as_env["transport/auth/usrpwd/user"], as_env["transport/auth/usrpwd/password"]) == ("actor-0",
                                                                                             "pw-actor-0")
    with pytest.raises(BusSecurityError, match="'actor-7' has no line in"):
        security_values(client.model_copy(update={"security": security.as_user("actor-7")}), {})
    with pytest.raises(BusSecurityError, match="has no user"):
        security_values(client.model_copy(update={"security": security}), {})
    credentials.write_text("actor-0 pw\n")
    with pytest.raises(BusSecurityError, match="actors:1 is not a `user:password` line"):
        security_values(client, {})


def test_access_control_file_goes_to_routers_only(tmp_path: Path) -> None:
    path = tmp_path / "access_control.json"
    acl = role_access_control(RUN, ["actor-0"])
    path.write_text(json.dumps(acl))
    security = BusSecurity(access_control_file=path)
    assert security_values(BusSettings(mode="router", listen=["tcp/127.0.0.1:7447"], security=security))[
        "access_control"] == acl
    assert "access_control" not in security_values(BusSettings(mode="client", connect=["tcp/127.0.0.1:7447"],
                                                               security=security))
    path.write_text("[1, 2]")
    with pytest.raises(BusSecurityError, match="must hold a JSON object"):
        security_values(BusSettings(mode="router", security=security))
    with pytest.raises(ValueError, match="not both"):
        BusSecurity(access_control=acl, access_control_file=path)


def test_example_files_match_what_zenoh_config_builds(monkeypatch: pytest.MonkeyPatch) -> None:
    """deploy/zenoh/*.json5: deploy/run.yaml's security as Zenoh config, for zenohd or a foreign client."""
    config = build_config(yaml.safe_load((DEPLOY / "run.yaml").read_text()))
    security = config.bus.security.model_copy(update={
        "access_control_file": None, "access_control": role_access_control("compose", ["actor-0", "actor-1",
                                                                                      "robot-0"])})
    router = config.bus.model_copy(update={"mode": "router", "listen": ["tls/0.0.0.0:7447"], "connect": [],
                                           "security": security})
    client = config.bus.model_copy(update={"mode": "client", "connect": ["tls/router:7447"],
                                           "security": security.as_user("robot-0")})
    monkeypatch.setenv("POGRL_BUS_PASSWORD", "REPLACE-WITH-ROBOT-0-PASSWORD")
    for name, settings in (("router-secure.json5", router), ("client-secure.json5", client)):
        example = zenoh.Config.from_json5((DEPLOY / "zenoh" / name).read_text())  # Zenoh itself parses it
        built = zenoh_config(settings)
        for key in [*security_values(settings), "mode", "listen/endpoints", "connect/endpoints"]:
            assert json.loads(example.get_json(key)) == json.loads(built.get_json(key)), (name, key)


# -- real sessions ------------------------------------------------------------------------------------------

@pytest.fixture
def tls_router(certs: Path, sessions: list[ZenohBus], free_port: Callable[[], int]) -> Callable[..., str]:
    def start(mtls: bool = False) -> str:
        endpoint = f"tls/127.0.0.1:{free_port()}"
        tls = TlsSettings(root_ca_certificate=certs / "ca.pem", certificate=certs / "router.pem",
                          private_key=certs / "router.key", mtls=mtls)
        _open(sessions, BusSettings(mode="router", listen=[endpoint], security=BusSecurity(tls=tls)))
        return endpoint
    return start


def test_tls_client_with_the_ca_joins_and_exchanges(certs: Path, sessions: list[ZenohBus],
                                                    tls_router: Callable[..., str]) -> None:
    endpoint = tls_router()
    security = BusSecurity(tls=TlsSettings(root_ca_certificate=certs / "ca.pem"))
    a = _open(sessions, _client(endpoint, security))
    b = _open(sessions, _client(endpoint.replace("127.0.0.1", "localhost"), security))
    assert _exchange(a, b)


def test_plain_tcp_and_a_foreign_ca_are_refused_by_a_tls_router(certs: Path, sessions: list[ZenohBus],
                                                                tls_router: Callable[..., str]) -> None:
    endpoint = tls_router()
    _refused(sessions, _client(endpoint.replace("tls/", "tcp/"), BusSecurity(), REFUSE_S))
    foreign = BusSecurity(tls=TlsSettings(root_ca_certificate=certs / "other-ca.pem"))
    _refused(sessions, _client(endpoint, foreign, REFUSE_S))


def test_mtls_needs_a_client_certificate(certs: Path, sessions: list[ZenohBus],
                                         tls_router: Callable[..., str]) -> None:
    endpoint = tls_router(mtls=True)
    no_cert = BusSecurity(tls=TlsSettings(root_ca_certificate=certs / "ca.pem"))
    _refused(sessions, _client(endpoint, no_cert, REFUSE_S))
    with_cert = BusSecurity(tls=TlsSettings(root_ca_certificate=certs / "ca.pem", certificate=certs / "client.pem",
                                            private_key=certs / "client.key", mtls=True))
    a = _open(sessions, _client(endpoint, with_cert))
    b = _open(sessions, _client(endpoint, with_cert))
    assert _exchange(a, b)


@pytest.fixture
def auth_router(tmp_path: Path, sessions: list[ZenohBus], free_port: Callable[[], int]) -> str:
    users = tmp_path / "users.txt"
    users.write_text("actor-0:right-password-1234\nlearner:right-password-1234\nguest:guest-password-1234\n")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    security = BusSecurity(usrpwd=UserPassword(dictionary_file=users),
                           access_control=role_access_control(RUN, ["actor-0"]))
    _open(sessions, BusSettings(mode="router", listen=[endpoint], security=security))
    return endpoint


def _user(endpoint: str, user: str, timeout: float = DEADLINE_S) -> BusSettings:
    """A client authenticating as `user` with the password in $POGRL_BUS_PASSWORD."""
    return BusSettings(mode="client", connect=[endpoint], connect_timeout_s=timeout,
                       security=BusSecurity(usrpwd=UserPassword(user=user)))


def test_right_credentials_join_wrong_or_none_are_refused(auth_router: str, sessions: list[ZenohBus],
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("POGRL_BUS_PASSWORD", "right-password-1234")
    a = _open(sessions, _user(auth_router, "actor-0"))
    b = _open(sessions, _user(auth_router, "learner"))
    assert _exchange(a, b)
    monkeypatch.setenv("POGRL_BUS_PASSWORD", "wrong-password-1234")
    _refused(sessions, _user(auth_router, "actor-0", REFUSE_S))
    monkeypatch.delenv("POGRL_BUS_PASSWORD")
    _refused(sessions, BusSettings(mode="client", connect=[auth_router], connect_timeout_s=REFUSE_S))


def test_access_control_keeps_an_authenticated_outsider_out_of_the_run(auth_router: str, sessions: list[ZenohBus],
                                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("POGRL_BUS_PASSWORD", "right-password-1234")
    member = _open(sessions, _user(auth_router, "actor-0"))
    learner = _open(sessions, _user(auth_router, "learner"))
    monkeypatch.setenv("POGRL_BUS_PASSWORD", "guest-password-1234")
    guest = _open(sessions, _user(auth_router, "guest"))  # authenticated: it connects
    inbox = learner.subscribe(KEY).inbox
    assert _exchange(member, learner, payload=b"member")  # the route exists and members get through
    for _ in range(20):
        guest.publish(KEY, b"guest", reliable=True)
    member.publish(KEY, b"after", reliable=True)  # sent after the guest's puts
    received: list[bytes] = []
    deadline = time.monotonic() + DEADLINE_S
    while b"after" not in received and time.monotonic() < deadline:
        sample = inbox.get(timeout=0.05)
        if sample is not None:
            received.append(sample.payload)
    assert b"after" in received
    assert b"guest" not in received
