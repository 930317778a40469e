"""deploy/compose.yml: valid, and the same services, commands and environment as the local launcher
(`pogrl cluster up` and `pogrl train`); deploy/Dockerfile is tests/deploy/test_image.py's."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from typing import Any, ClassVar

import pytest

from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import build_config
from pogrl.services.runtime import launcher
from pogrl.services.runtime.topology import ENVIRONMENT, SERVICES, Placement, service_args, services
from tests.deploy.conftest import DEPLOY, load_yaml

COMPOSE_PLACEMENT = Placement(config="/config/run.yaml", connect="tls/router:7447", listen="tls/0.0.0.0:7447",
                              run_dir="/runs/latest", api_port=8000, api_host="0.0.0.0",
                              api_token_file="/run/secrets/pogrl_api_token", router_config=True,
                              restart_in_place=True)
BUS = "/run/secrets/pogrl-bus"  # where deploy/run.yaml's bus.security finds its files
SERVICE_KEYS = {"image", "build", "command", "environment", "volumes", "healthcheck", "depends_on", "ports",
                "deploy", "shm_size", "init", "restart", "secrets"}


def _pogrl(compose: dict[str, Any]) -> dict[str, Any]:
    """The run's services: those without a profile (tests/deploy/test_monitoring.py has the others)."""
    return {name: service for name, service in compose["services"].items() if "profiles" not in service}


def test_compose_names_exactly_the_topologys_services(compose: dict[str, Any]) -> None:
    assert set(_pogrl(compose)) == set(SERVICES)
    for name, service in _pogrl(compose).items():
        assert set(service) <= SERVICE_KEYS, name
        assert service["command"][0] == name  # the role is the command


def test_compose_commands_and_environment_match_the_topology(compose: dict[str, Any]) -> None:
    for name, service in _pogrl(compose).items():
        assert tuple(service["command"]) == service_args(name, COMPOSE_PLACEMENT), name
        assert service["environment"] == ENVIRONMENT, name
    expected = {s.role: s for s in services(COMPOSE_PLACEMENT, actors=1)}
    assert expected["actor"].args == (*compose["services"]["actor"]["command"], "--index", "0")  # entrypoint adds it


def test_compose_structure(compose: dict[str, Any]) -> None:
    svc = _pogrl(compose)
    assert "multicast" not in (DEPLOY / "compose.yml").read_text().split("x-pogrl")[1].split("services:")[0]
    for name, service in svc.items():
        assert service["healthcheck"]["test"] == ["CMD", "pogrl-healthcheck"], name
        assert "./run.yaml:/config/run.yaml:ro" in service["volumes"], name  # one config for all
        assert service["shm_size"] == "1gb", name
        for dependency, condition in service.get("depends_on", {}).items():
            assert dependency in svc, name
            assert condition == {"condition": "service_healthy"}, name
        for arg in service["command"]:
            assert not arg.startswith(("tcp/", "tls/")) or arg in ("tls/router:7447", "tls/0.0.0.0:7447")
    assert set(svc["actor"]["depends_on"]) == {"scheduler", "learner"}
    assert all("router" in svc[s]["depends_on"] for s in ("scheduler", "learner", "api"))
    assert int(svc["actor"]["deploy"]["replicas"]) >= 1
    assert "--index" not in svc["actor"]["command"]
    assert svc["api"]["ports"] == ["127.0.0.1:8000:8000"]
    assert svc["api"]["secrets"][0] == "pogrl_api_token"
    assert compose["secrets"]["pogrl_api_token"]["file"] == "./secrets/api_token"
    assert "runs:/runs" in svc["learner"]["volumes"]
    assert "runs:/runs" in svc["scheduler"]["volumes"]  # its state file outlives the container
    assert svc["learner"]["command"][-1] == "--resume-if-present"
    assert "runs" in compose["volumes"]
    assert svc["router"]["build"] == {"context": "..", "dockerfile": "deploy/Dockerfile"}
    assert build_config(load_yaml(DEPLOY / "run.yaml")).run_id == "compose"  # the mounted config is valid


def _mounts(service: dict[str, Any]) -> dict[str, str]:
    """A service's bus secrets: target file -> source secret."""
    return {m["target"]: m["source"] for m in service["secrets"] if isinstance(m, dict)}


def test_each_service_mounts_only_its_own_bus_secrets(compose: dict[str, Any]) -> None:
    """The files `pogrl secrets init deploy/secrets` writes, at the paths deploy/run.yaml names, each service
    with the CA and its own credentials; only the router with the dictionary, access control and its key."""
    svc, secrets = _pogrl(compose), compose["secrets"]
    own = {"router": "pogrl_bus_control", "scheduler": "pogrl_bus_scheduler", "api": "pogrl_bus_api",
           "learner": "pogrl_bus_learner", "actor": "pogrl_bus_actors"}
    router_only = {f"{BUS}/router.pem": "pogrl_bus_router_certificate", f"{BUS}/router.key": "pogrl_bus_router_key",
                   f"{BUS}/users": "pogrl_bus_users", f"{BUS}/access_control.json": "pogrl_bus_access_control"}
    for name, service in svc.items():
        expected = {f"{BUS}/ca.pem": "pogrl_bus_ca", f"{BUS}/credentials": own[name]}
        assert _mounts(service) == (expected | router_only if name == "router" else expected), name
    files = {"pogrl_bus_ca": "ca.pem", "pogrl_bus_router_certificate": "router.pem",
             "pogrl_bus_router_key": "router.key", "pogrl_bus_users": "users",
             "pogrl_bus_access_control": "access_control.json", "pogrl_bus_actors": "actors",
             **{f"pogrl_bus_{role}": f"credentials/{role}" for role in ("scheduler", "learner", "api", "control")}}
    assert {k: v["file"] for k, v in secrets.items() if k.startswith("pogrl_bus_")} == {
        k: f"./secrets/{v}" for k, v in files.items()}
    security = build_config(load_yaml(DEPLOY / "run.yaml")).bus.security
    assert security.usrpwd is not None
    assert security.tls is not None
    assert str(security.usrpwd.credentials_file) == f"{BUS}/credentials"
    assert str(security.usrpwd.dictionary_file) == f"{BUS}/users"
    assert str(security.access_control_file) == f"{BUS}/access_control.json"
    assert str(security.tls.root_ca_certificate) == f"{BUS}/ca.pem"
    assert (str(security.tls.certificate), str(security.tls.private_key)) == (f"{BUS}/router.pem", f"{BUS}/router.key")


def test_the_secrets_compose_names_are_those_pogrl_secrets_init_writes(tmp_path: Path) -> None:
    from pogrl.services.bus.credentials import init_deployment

    init_deployment(tmp_path, "compose", actors=2, tls=False, container_readable=True)
    compose = load_yaml(DEPLOY / "compose.yml")
    used = {s if isinstance(s, str) else s["source"]
            for service in _pogrl(compose).values() for s in service["secrets"]}
    assert set(compose["secrets"]) - used == {"grafana_admin_password"}  # the monitoring profile's, made by hand
    for name, secret in compose["secrets"].items():
        if name not in used:
            continue
        if "router." in secret["file"] or "ca.pem" in secret["file"]:
            continue  # made only with TLS (openssl), by the same init
        assert (tmp_path / secret["file"].removeprefix("./secrets/")).is_file(), name


def test_entrypoint_gives_each_role_its_bus_user(tmp_path: Path) -> None:
    """deploy/entrypoint.sh, with a stand-in `pogrl` and `python` on PATH: actors are actor-INDEX (from --index
    or the replica's index), the router's health check is `control`, other roles their own name."""
    fake = tmp_path / "bin"
    fake.mkdir()
    (fake / "pogrl").write_text('#!/bin/sh\necho "$POGRL_BUS_USER $*"\n')
    (fake / "python").write_text("#!/bin/sh\necho 6\n")  # cli_cluster actor-index
    for tool in fake.iterdir():
        tool.chmod(0o755)
    cases = {("actor", "--config", "c"): "actor-6 actor --config c --index 6",
             ("actor", "--index", "3"): "actor-3 actor --index 3", ("actor", "--index=4"): "actor-4 actor --index=4",
             ("router", "--listen", "x"): "control router --listen x", ("learner",): "learner learner"}
    env = {"PATH": f"{fake}:/usr/bin:/bin", "POGRL_STATE_DIR": str(tmp_path / "state")}
    for args, expected in cases.items():
        out = subprocess.run(["sh", str(DEPLOY / "entrypoint.sh"), *args], capture_output=True, text=True,
                             env=env, check=True).stdout.strip()
        assert out == expected, args
        assert (tmp_path / "state" / "bus_user").read_text().strip() == expected.split()[0]


def test_dev_override_mounts_the_source(compose: dict[str, Any]) -> None:
    dev = load_yaml(DEPLOY / "compose.dev.yml")
    assert set(dev["services"]) == set(_pogrl(compose))
    for name, service in dev["services"].items():
        assert "../pogrl:/src/pogrl:ro" in service["volumes"], name
        assert service["environment"]["PYTHONPATH"] == "/src", name
    assert (DEPLOY.parent / "pogrl" / "__init__.py").exists()


@pytest.mark.skipif(shutil.which("docker") is None, reason="no docker CLI")
def test_docker_compose_config_accepts_the_files(tmp_path: Path) -> None:
    probe = subprocess.run(["docker", "compose", "version"], capture_output=True, check=False)
    if probe.returncode != 0:
        pytest.skip("the docker CLI has no compose plugin (`docker compose version` fails); "
                    "the structure tests above stand in for it")
    for files, profiles in ((["compose.yml"], []), (["compose.yml", "compose.dev.yml"], []),
                            (["compose.yml"], ["--profile", "monitoring"])):
        args = [a for f in files for a in ("-f", str(DEPLOY / f))]
        result = subprocess.run(["docker", "compose", *args, *profiles, "config", "--quiet"], capture_output=True,
                                check=False, timeout=60)
        assert result.returncode == 0, result.stderr.decode()


class _RecordingGroup:
    """Stands in for ProcessGroup inside train_processes: records what it would start."""

    started: ClassVar[list[tuple[str, list[str]]]] = []
    forked: ClassVar[list[str]] = []  # the names started from the warm interpreter

    child_env: ClassVar[Any] = None

    def __init__(self, log_dir: Path, child_env: Any = None, warm: Any = None) -> None:
        self.log_dir = log_dir
        type(self).started = []
        type(self).forked = []
        type(self).child_env = child_env

    def start(self, name: str, args: list[str], warm: bool = False) -> None:
        self.started.append((name, args))
        if warm:
            self.forked.append(name)

    def exited(self) -> list[Any]:
        return []

    def stop_all(self) -> None:
        pass


class _DoneWatch:
    def __init__(self, bus: Any, keys: Any, bounds: Any = None, learners: int = 1) -> None:
        self.mixing = self.report = None
        self.done = True

    def poll(self, timeout: float) -> None:
        pass


def test_pogrl_train_starts_the_same_services_as_the_topology(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    attached: list[Any] = []
    monkeypatch.setattr(launcher, "ProcessGroup", _RecordingGroup)
    monkeypatch.setattr(launcher, "connect_when_ready",
                        lambda settings, peer_alive: attached.append(settings) or MemoryBus(MemoryHub()))
    monkeypatch.setattr(launcher, "Watch", _DoneWatch)
    config = build_config({"actors": 3, "steps": 64})
    with pytest.raises(launcher.RunFailedError, match="summary"):  # nothing ran, so no summary
        launcher.train_processes(config, tmp_path, progress=False, api_port=8123)
    # the launcher restarts crashed actors and numbers the restarts; `--restart 0` is the CLI default
    started = [(name, args[:-2] if args[-2:] == ["--restart", "0"] else args)
               for name, args in _RecordingGroup.started]
    endpoint = started[0][1][2]
    placement = Placement(config=str(tmp_path / "config.yaml"), connect=endpoint, listen=endpoint,
                          run_dir=str(tmp_path), api_port=8123, router_config=True, scheduler_state=True)
    assert [(s.name, list(s.args)) for s in services(placement, actors=3)] == started
    assert _RecordingGroup.forked == ["learner", "actor-0", "actor-1", "actor-2"]  # the roles that import torch
    # each child its own bus user (the router dials nobody), the launcher's own session the control user
    env = _RecordingGroup.child_env
    assert {name: env(name).get("POGRL_BUS_USER") for name, _ in started} == {
        "router": None, "scheduler": "scheduler", "api": "api", "learner": "learner", "actor-0": "actor-0",
        "actor-1": "actor-1", "actor-2": "actor-2"}
    assert attached[0].security.usrpwd.user == "control"
    recorded = launcher.load_config(tmp_path / "config.yaml").bus.security  # what the router reads
    assert recorded.access_control_file == tmp_path / "secrets" / "access_control.json"


def test_process_group_gives_every_child_the_topology_environment(tmp_path: Path,
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    from pogrl.services.runtime import processes

    seen: list[dict[str, str]] = []

    class FakePopen:
        def __init__(self, command: list[str], **kwargs: Any) -> None:
            seen.append(kwargs["env"])

    monkeypatch.setattr(processes.subprocess, "Popen", FakePopen)
    group = processes.ProcessGroup(tmp_path)
    group.start("actor-0", ["actor"])
    for child in group.children:
        child.log.close()
    assert ENVIRONMENT.items() <= seen[0].items()
