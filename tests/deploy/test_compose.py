"""deploy/compose.yml and deploy/Dockerfile: valid, and the same services, commands and environment as the
local launcher (`pogrl cluster up` and `pogrl train`)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from typing import Any, ClassVar

import pytest

from pogrl.services import launcher
from pogrl.services.bus import MemoryBus, MemoryHub
from pogrl.services.settings import build_config
from pogrl.services.topology import ENVIRONMENT, SERVICES, Placement, service_args, services
from tests.deploy.conftest import DEPLOY, load_yaml

COMPOSE_PLACEMENT = Placement(config="/config/run.yaml", connect="tcp/router:7447", listen="tcp/0.0.0.0:7447",
                              run_dir="/runs/latest", api_port=8000, api_host="0.0.0.0",
                              api_token_file="/run/secrets/pogrl_api_token", restart_in_place=True)
SERVICE_KEYS = {"image", "build", "command", "environment", "volumes", "healthcheck", "depends_on", "ports",
                "deploy", "shm_size", "init", "restart", "secrets"}


def test_compose_names_exactly_the_topologys_services(compose: dict[str, Any]) -> None:
    assert set(compose["services"]) == set(SERVICES)
    for name, service in compose["services"].items():
        assert set(service) <= SERVICE_KEYS, name
        assert service["command"][0] == name  # the role is the command


def test_compose_commands_and_environment_match_the_topology(compose: dict[str, Any]) -> None:
    for name, service in compose["services"].items():
        assert tuple(service["command"]) == service_args(name, COMPOSE_PLACEMENT), name
        assert service["environment"] == ENVIRONMENT, name
    expected = {s.role: s for s in services(COMPOSE_PLACEMENT, actors=1)}
    assert expected["actor"].args == (*compose["services"]["actor"]["command"], "--index", "0")  # entrypoint adds it


def test_compose_structure(compose: dict[str, Any]) -> None:
    svc = compose["services"]
    assert "multicast" not in (DEPLOY / "compose.yml").read_text().split("x-pogrl")[1].split("services:")[0]
    for name, service in svc.items():
        assert service["healthcheck"]["test"] == ["CMD", "pogrl-healthcheck"], name
        assert "./run.yaml:/config/run.yaml:ro" in service["volumes"], name  # one config for all
        assert service["shm_size"] == "1gb", name
        for dependency, condition in service.get("depends_on", {}).items():
            assert dependency in svc, name
            assert condition == {"condition": "service_healthy"}, name
        for arg in service["command"]:
            assert not arg.startswith("tcp/") or arg in ("tcp/router:7447", "tcp/0.0.0.0:7447")
    assert set(svc["actor"]["depends_on"]) == {"scheduler", "learner"}
    assert all("router" in svc[s]["depends_on"] for s in ("scheduler", "learner", "api"))
    assert int(svc["actor"]["deploy"]["replicas"]) >= 1
    assert "--index" not in svc["actor"]["command"]
    assert svc["api"]["ports"] == ["127.0.0.1:8000:8000"]
    assert svc["api"]["secrets"] == ["pogrl_api_token"]
    assert compose["secrets"]["pogrl_api_token"]["file"] == "./secrets/api_token"
    assert "runs:/runs" in svc["learner"]["volumes"]
    assert "runs:/runs" in svc["scheduler"]["volumes"]  # its state file outlives the container
    assert svc["learner"]["command"][-1] == "--resume-if-present"
    assert "runs" in compose["volumes"]
    assert svc["router"]["build"] == {"context": "..", "dockerfile": "deploy/Dockerfile"}
    assert build_config(load_yaml(DEPLOY / "run.yaml")).run_id == "compose"  # the mounted config is valid


def test_dev_override_mounts_the_source(compose: dict[str, Any]) -> None:
    dev = load_yaml(DEPLOY / "compose.dev.yml")
    assert set(dev["services"]) == set(compose["services"])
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
    for files in (["compose.yml"], ["compose.yml", "compose.dev.yml"]):
        args = [a for f in files for a in ("-f", str(DEPLOY / f))]
        result = subprocess.run(["docker", "compose", *args, "config", "--quiet"], capture_output=True,
                                check=False, timeout=60)
        assert result.returncode == 0, result.stderr.decode()


def test_dockerfile() -> None:
    text = (DEPLOY / "Dockerfile").read_text()
    assert "FROM python:${PYTHON_VERSION}-slim" in text
    assert "ARG TORCH_INDEX_URL=https://download.pytorch.org/whl/cpu" in text
    assert 'pip install --extra-index-url "${TORCH_INDEX_URL}" -c constraints.txt .' in text
    assert "\nUSER pogrl\n" in text
    assert 'ENTRYPOINT ["pogrl-entrypoint"]' in text
    assert 'HEALTHCHECK' in text
    assert 'CMD ["pogrl-healthcheck"]' in text
    entry = (DEPLOY / "entrypoint.sh").read_text()
    assert "export OMP_NUM_THREADS=1" in entry
    assert 'exec pogrl "$@"' in entry
    for script in ("entrypoint.sh", "healthcheck.sh", "zenoh/gen-certs.sh"):
        assert subprocess.run(["sh", "-n", str(DEPLOY / script)], check=False).returncode == 0, script


class _RecordingGroup:
    """Stands in for ProcessGroup inside train_processes: records what it would start."""

    started: ClassVar[list[tuple[str, list[str]]]] = []

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = log_dir
        type(self).started = []

    def start(self, name: str, args: list[str]) -> None:
        self.started.append((name, args))

    def exited(self) -> list[Any]:
        return []

    def stop_all(self) -> None:
        pass


class _DoneWatch:
    def __init__(self, bus: Any, keys: Any) -> None:
        self.mixing = self.report = None
        self.done = True

    def poll(self, timeout: float) -> None:
        pass


def test_pogrl_train_starts_the_same_services_as_the_topology(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(launcher, "ProcessGroup", _RecordingGroup)
    monkeypatch.setattr(launcher, "connect_when_ready", lambda settings, peer_alive: MemoryBus(MemoryHub()))
    monkeypatch.setattr(launcher, "Watch", _DoneWatch)
    config = build_config({"actors": 3, "steps": 64})
    with pytest.raises(launcher.RunFailedError, match="summary"):  # nothing ran, so no summary
        launcher.train_processes(config, tmp_path, progress=False, api_port=8123)
    # the launcher restarts crashed actors and numbers the restarts; `--restart 0` is the CLI default
    started = [(name, args[:-2] if args[-2:] == ["--restart", "0"] else args)
               for name, args in _RecordingGroup.started]
    endpoint = started[0][1][-1]
    placement = Placement(config=str(tmp_path / "config.yaml"), connect=endpoint, listen=endpoint,
                          run_dir=str(tmp_path), api_port=8123, scheduler_state=True)
    assert [(s.name, list(s.args)) for s in services(placement, actors=3)] == started


def test_process_group_gives_every_child_the_topology_environment(tmp_path: Path,
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    from pogrl.services import processes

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
