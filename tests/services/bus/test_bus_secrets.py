"""A run's bus credentials: `pogrl secrets init` (files, modes, certificates that a real TLS router and its
clients accept) and the embedded default's RUN_DIR/secrets/ (per-role users handed to each child)."""

from __future__ import annotations

import json
import shutil
import stat
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from pogrl.cli.api import from_run_dir
from pogrl.proto import Keys
from pogrl.services.bus.credentials import (
    ACL_FILE,
    ACTORS_FILE,
    API_TOKEN_FILE,
    API_URL_FILE,
    ATTACH_USER,
    CREDENTIALS_DIR,
    SECURITY_FILE,
    USERS_FILE,
    SecretsError,
    attach_user,
    init_deployment,
    read_api_token,
    write_embedded_secrets,
)
from pogrl.services.bus.security import (
    PASSWORD_ENV,
    USER_ENV,
    BusSecurity,
    parse_credentials,
    role_access_control,
)
from pogrl.services.bus.zenoh_bus import ZenohBus
from pogrl.services.config.settings import BusSettings, build_config, load_config
from pogrl.services.roles.api.settings import TOKEN_ENV
from pogrl.services.runtime import processes

DEADLINE_S = 10.0


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def _users(path: Path) -> dict[str, str]:
    return parse_credentials(path.read_text(), str(path))


# -- pogrl secrets init ---------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def deployment(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if shutil.which("openssl") is None:
        pytest.skip("openssl is not installed: cannot make certificates")
    directory = tmp_path_factory.mktemp("deploy") / "secrets"
    init_deployment(directory, "dep", actors=2, robots=("robot-0", "arm-1"), hosts=["10.0.0.5", "router"])
    return directory


def test_init_writes_every_role_its_own_owner_only_credentials(deployment: Path) -> None:
    users = _users(deployment / USERS_FILE)
    assert set(users) == {"learner", "scheduler", "api", "control", "actor-0", "actor-1", "robot-0", "arm-1"}
    assert len(set(users.values())) == len(users)  # every password its own
    assert all(len(password) >= 32 for password in users.values())
    assert _users(deployment / ACTORS_FILE) == {a: users[a] for a in ("actor-0", "actor-1", "robot-0", "arm-1")}
    for user, password in users.items():
        assert _users(deployment / CREDENTIALS_DIR / user) == {user: password}
    assert json.loads((deployment / ACL_FILE).read_text()) == role_access_control(
        "dep", ["actor-0", "actor-1", "robot-0", "arm-1"])
    assert _mode(deployment) == 0o700
    secret = [deployment / n for n in (USERS_FILE, ACTORS_FILE, ACL_FILE, API_TOKEN_FILE, "ca.key", "router.key")]
    secret += list((deployment / CREDENTIALS_DIR).iterdir())
    assert {p.name: _mode(p) for p in secret} == {p.name: 0o600 for p in secret}
    assert _mode(deployment / "ca.pem") == _mode(deployment / "router.pem") == 0o644


def test_the_router_certificate_names_every_host_clients_dial(deployment: Path) -> None:
    text = subprocess.run(["openssl", "x509", "-in", str(deployment / "router.pem"), "-noout", "-text"],
                          capture_output=True, text=True, check=True).stdout
    for name in ("IP Address:10.0.0.5", "DNS:router", "DNS:pogrl-router", "DNS:localhost", "IP Address:127.0.0.1"):
        assert name in text
    verify = subprocess.run(["openssl", "verify", "-CAfile", str(deployment / "ca.pem"),
                             str(deployment / "router.pem")], capture_output=True, text=True, check=False)
    assert verify.returncode == 0, verify.stderr


def test_the_fragment_runs_a_tls_router_that_holds_each_user_to_its_role(
        deployment: Path, free_port: Callable[[], int]) -> None:
    fragment = load_config(deployment / SECURITY_FILE).bus.security
    endpoint = f"tls/127.0.0.1:{free_port()}"
    keys = Keys("dep")
    opened: list[ZenohBus] = [ZenohBus(BusSettings(mode="router", listen=[endpoint], security=fragment))]

    def client(user: str, credentials: Path) -> ZenohBus:
        security = fragment.model_copy(update={"usrpwd": fragment.usrpwd.model_copy(  # type: ignore[union-attr]
            update={"credentials_file": credentials})}).as_user(user)
        opened.append(ZenohBus(BusSettings(mode="client", connect=[endpoint], security=security)))
        return opened[-1]

    try:
        learner = client("learner", deployment / CREDENTIALS_DIR / "learner")
        actor = client("actor-1", deployment / ACTORS_FILE)  # a replica set's file: its own line
        commands = learner.subscribe(keys.command).inbox
        chunks = learner.subscribe(keys.all_chunks).inbox  # declared after commands, on the same link
        deadline = time.monotonic() + DEADLINE_S
        sample = None
        while sample is None and time.monotonic() < deadline:
            actor.publish(keys.chunk("actor-1"), b"ready", reliable=True)
            sample = chunks.get(timeout=0.05)
        assert sample is not None  # both subscriptions are in place: the actor-1 credential works over TLS
        actor.publish(keys.command, b"forged", reliable=True)
        actor.publish(keys.chunk("actor-1"), b"after", reliable=True)
        while sample is not None and sample.payload != b"after":
            sample = chunks.get(timeout=DEADLINE_S)
        assert sample is not None
        assert all(s.payload != b"forged" for s in commands.drain())  # it went first on the same link
    finally:
        for bus in reversed(opened):
            bus.close()


def test_init_refuses_to_replace_credentials_unless_forced(tmp_path: Path) -> None:
    init_deployment(tmp_path / "s", "dep", actors=1, tls=False)
    before = (tmp_path / "s" / USERS_FILE).read_text()
    with pytest.raises(SecretsError, match="exists"):
        init_deployment(tmp_path / "s", "dep", actors=1, tls=False)
    init_deployment(tmp_path / "s", "dep", actors=1, tls=False, force=True, container_readable=True)
    assert (tmp_path / "s" / USERS_FILE).read_text() != before
    assert _mode(tmp_path / "s" / USERS_FILE) == 0o644  # for compose; the directory stays owner-only
    assert _mode(tmp_path / "s") == 0o700
    assert "tls" not in load_config(tmp_path / "s" / SECURITY_FILE).bus.security.model_dump(exclude_none=True)


def test_secrets_init_command(tmp_path: Path) -> None:
    from pogrl.cli.main import app

    ok = CliRunner().invoke(app, ["secrets", "init", str(tmp_path / "s"), "--run-id", "dep", "--actors", "3",
                                  "--robot", "wam-0", "--no-tls"])
    assert ok.exit_code == 0, ok.output
    assert {"actor-2", "wam-0"} <= set(_users(tmp_path / "s" / USERS_FILE))
    again = CliRunner().invoke(app, ["secrets", "init", str(tmp_path / "s"), "--run-id", "dep", "--no-tls"])
    assert again.exit_code == 2
    bad = CliRunner().invoke(app, ["secrets", "init", str(tmp_path / "t"), "--run-id", "dep", "--robot", "learner",
                                   "--no-tls"])
    assert bad.exit_code == 2
    assert "bus user of a service" in bad.output


# -- the embedded default -------------------------------------------------------------------------------------

@pytest.fixture
def embedded(tmp_path: Path) -> tuple[Any, Any, Path]:
    config = build_config({"run_id": "local", "actors": 3})
    return write_embedded_secrets(tmp_path, config, api_port=8123, environ={}), config, tmp_path


def test_a_local_run_gets_fresh_owner_only_credentials_for_each_role(embedded: Any) -> None:
    secrets, config, run_dir = embedded
    directory = run_dir / "secrets"
    users = _users(directory / USERS_FILE)
    assert set(users) == {"learner", "scheduler", "api", "control", "actor-0", "actor-1", "actor-2", "robot-0",
                          ATTACH_USER}
    assert _mode(directory) == 0o700
    assert {p.name: _mode(p) for p in directory.iterdir()} == {USERS_FILE: 0o600, ACL_FILE: 0o600,
                                                               API_TOKEN_FILE: 0o600}
    acl = json.loads((directory / ACL_FILE).read_text())
    assert acl == role_access_control("local", ["actor-0", "actor-1", "actor-2", "robot-0"], any_actor=[ATTACH_USER])
    again = write_embedded_secrets(run_dir, config, api_port=8123, environ={})
    assert _users(directory / USERS_FILE)["learner"] != users["learner"]  # each start makes new ones
    assert again.api_token != secrets.api_token


def test_each_child_gets_its_own_user_and_only_the_api_its_token(embedded: Any) -> None:
    secrets, _, run_dir = embedded
    users = _users(run_dir / "secrets" / USERS_FILE)
    for name in ("learner", "scheduler", "actor-2"):
        assert secrets.child_env(name) == {USER_ENV: name, PASSWORD_ENV: users[name]}
    assert secrets.child_env("api") == {USER_ENV: "api", PASSWORD_ENV: users["api"], TOKEN_ENV: secrets.api_token}
    assert secrets.child_env("router") == {}  # it dials nobody
    assert read_api_token(run_dir) == secrets.api_token
    assert (run_dir / API_URL_FILE).read_text().strip() == "http://127.0.0.1:8123"
    assert from_run_dir(run_dir, None, None) == ("http://127.0.0.1:8123", secrets.api_token)
    assert from_run_dir(run_dir, "http://elsewhere:1", "given-token") == ("http://elsewhere:1", "given-token")


def test_the_run_config_records_the_files_and_robots_find_their_user(embedded: Any) -> None:
    secrets, config, run_dir = embedded
    security = secrets.secured(config).bus.security
    assert security.usrpwd.credentials_file == run_dir / "secrets" / USERS_FILE
    assert security.access_control_file == run_dir / "secrets" / ACL_FILE
    assert attach_user(security, "robot-0") == "robot-0"  # the default robot has its own user
    assert attach_user(security, "wam-0") == ATTACH_USER  # an id the run did not know
    assert attach_user(BusSecurity(), "wam-0") == "wam-0"


def test_a_users_own_api_token_is_never_written(tmp_path: Path) -> None:
    config = build_config({"actors": 1})
    write_embedded_secrets(tmp_path, config, api_port=8123, environ={})
    secrets = write_embedded_secrets(tmp_path, config, api_port=8123, environ={TOKEN_ENV: "x" * 32})
    assert secrets.api_token is None
    assert not (tmp_path / "secrets" / API_TOKEN_FILE).exists()  # the earlier start's is gone too
    write_embedded_secrets(tmp_path, config, api_port=None, environ={})
    assert not (tmp_path / API_URL_FILE).exists()


def test_children_get_their_own_variables_and_never_the_launchers_bus_credentials(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[dict[str, str]] = []

    class FakePopen:
        def __init__(self, command: list[str], **kwargs: Any) -> None:
            seen.append(kwargs["env"])

    monkeypatch.setattr(processes.subprocess, "Popen", FakePopen)
    monkeypatch.setenv(USER_ENV, "control")
    monkeypatch.setenv(PASSWORD_ENV, "the-launchers-password")
    group = processes.ProcessGroup(tmp_path, child_env=lambda name: {USER_ENV: name} if name != "router" else {})
    group.start("router", ["router"])
    group.start("actor-0", ["actor"])
    for child in group.children:
        child.log.close()
    assert USER_ENV not in seen[0]
    assert PASSWORD_ENV not in seen[0]
    assert seen[1][USER_ENV] == "actor-0"
    assert PASSWORD_ENV not in seen[1]
