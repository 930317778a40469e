"""RunRoles: every role of a local run is restarted when it exits, the learner from its checkpoint; a role
the run cannot go on without that stays down fails it, the API does not (process group stand-ins)."""

from __future__ import annotations

from pathlib import Path

import pytest

from pogrl.services.runtime.launcher import role_command
from pogrl.services.runtime.processes import Child, ProcessGroup
from pogrl.services.runtime.supervisor import ActorSupervisor, RestartPolicy, RoleDownError, RunRoles, ServiceSupervisor
from pogrl.services.runtime.topology import Placement
from tests.services.runtime.test_supervisor import FakeChild, FakeGroup

NOW = RestartPolicy(max_restarts=2, backoff_s=0.0)
LOCAL = Placement(config="run/config.yaml", connect="tcp/127.0.0.1:7000", listen="tcp/127.0.0.1:7000",
                  run_dir="run", api_port=8000, router_config=True, scheduler_state=True)


def roles(group: FakeGroup, api: bool = True) -> RunRoles:
    def service(name: str) -> ServiceSupervisor:
        args = (lambda restart: role_command("learner", LOCAL, restart)) if name == "learner" else (lambda r: [name])
        return ServiceSupervisor(group, name, args, NOW)  # type: ignore[arg-type]

    actors = ActorSupervisor(group, lambda i, r: ["actor", str(i), str(r)], 1, NOW)  # type: ignore[arg-type]
    run = RunRoles(service("router"), service("scheduler"), service("learner"), actors,
                   service("api") if api else None)
    for supervisor in (*run.services, actors):
        supervisor.start()
    return run


def latest(group: FakeGroup, name: str) -> FakeChild:
    return [c for c in group.started if c.name == name][-1]


def test_a_killed_learner_is_restarted_from_its_checkpoint_and_counted() -> None:
    group = FakeGroup()
    run = roles(group)
    assert latest(group, "learner").args == role_command("learner", LOCAL, 0)
    assert "--resume-if-present" not in latest(group, "learner").args
    latest(group, "learner").process.returncode = -9
    run.poll()
    assert latest(group, "learner").args == role_command("learner", LOCAL, 1)
    assert latest(group, "learner").args[-1] == "--resume-if-present"
    latest(group, "router").process.returncode = -9
    run.poll()
    assert latest(group, "router").args == ["router"]  # the same endpoint: its arguments do not change
    assert run.restarts() == {"router": 1, "scheduler": 0, "learner": 1, "api": 0, "actors": 0}


@pytest.mark.parametrize("role", ["router", "scheduler", "learner"])
def test_a_role_the_run_needs_that_stays_down_fails_the_run(role: str) -> None:
    group = FakeGroup()
    run = roles(group)
    for _ in range(NOW.max_restarts):
        latest(group, role).process.returncode = 1
        run.poll()
    latest(group, role).process.returncode = 1
    with pytest.raises(RoleDownError, match=f"the {role} crashed past its restart budget") as error:
        run.poll()
    assert error.value.role == role


def test_training_goes_on_without_an_api_past_its_budget_but_not_without_actors() -> None:
    group = FakeGroup()
    run = roles(group)
    for _ in range(NOW.max_restarts + 1):
        latest(group, "api").process.returncode = 1
        run.poll()  # never raises for the API
    assert run.api is not None
    assert run.api.down
    for _ in range(NOW.max_restarts):
        latest(group, "actor-0").process.returncode = 1
        run.poll()
    latest(group, "actor-0").process.returncode = 1
    with pytest.raises(RoleDownError, match="every actor crashed past its restart budget"):
        run.poll()


def test_learner_arguments_at_start_and_on_restart() -> None:
    common = ["--config", "run/config.yaml", "--connect", "tcp/127.0.0.1:7000", "--run-dir", "run"]
    assert role_command("learner", LOCAL, 0) == ["learner", *common]
    assert role_command("learner", LOCAL, 2) == ["learner", *common, "--resume-if-present"]
    resumed = Placement(**{**LOCAL.__dict__, "resume": True})
    assert role_command("learner", resumed, 0) == ["learner", *common, "--resume"]
    assert role_command("learner", resumed, 3) == ["learner", *common, "--resume"]


def test_every_local_role_command_comes_from_the_topology() -> None:
    common = ["--config", "run/config.yaml", "--connect", "tcp/127.0.0.1:7000"]
    assert role_command("router", LOCAL, 0) == ["router", "--listen", "tcp/127.0.0.1:7000", "--config",
                                                "run/config.yaml"]
    assert role_command("scheduler", LOCAL, 0) == ["scheduler", *common, "--run-dir", "run"]
    assert role_command("scheduler", LOCAL, 1) == ["scheduler", *common, "--run-dir", "run", "--resume"]
    assert role_command("api", LOCAL, 0) == ["api", *common, "--api-port", "8000"]
    assert role_command("actor", LOCAL, 2, index=1) == ["actor", *common, "--index", "1", "--restart", "2"]


def test_a_replaced_child_keeps_its_place_so_the_router_is_stopped_last(tmp_path: Path,
                                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    group = ProcessGroup(tmp_path)

    def spawn(name: str, args: list[str], warm: bool = False) -> Child:
        return Child(name, object(), (tmp_path / f"{name}-{len(args)}.log").open("ab"))  # type: ignore[arg-type]

    monkeypatch.setattr(group, "_spawn", spawn)
    router = group.start("router", [])
    group.start("learner", [])
    replacement = group.replace(router, ["--again"])
    assert [c.name for c in group.children] == ["router", "learner"]
    assert group.children[0] is replacement
    assert router.log.closed
    for child in group.children:
        child.log.close()
