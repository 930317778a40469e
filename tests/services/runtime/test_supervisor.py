"""ServiceSupervisor: a service that exits is started again with its restart number, after a growing
backoff, until the restart budget is spent (a process group stand-in, no real processes)."""

from __future__ import annotations

from dataclasses import dataclass, field

from pogrl.services.runtime.supervisor import RestartPolicy, ServiceSupervisor


@dataclass
class FakeProcess:
    returncode: int | None = None

    def poll(self) -> int | None:
        return self.returncode


@dataclass
class FakeChild:
    name: str
    args: list[str]
    process: FakeProcess = field(default_factory=FakeProcess)


@dataclass
class FakeGroup:
    started: list[FakeChild] = field(default_factory=list)

    def start(self, name: str, args: list[str], warm: bool = False) -> FakeChild:
        self.started.append(FakeChild(name, args))
        return self.started[-1]

    def replace(self, child: FakeChild, args: list[str]) -> FakeChild:
        return self.start(child.name, args)


def _args(restart: int) -> list[str]:
    return ["scheduler", *(["--resume"] if restart else [])]


def test_a_crashed_service_is_restarted_with_resume_until_the_budget_is_spent() -> None:
    group = FakeGroup()
    supervisor = ServiceSupervisor(group, "scheduler", _args, RestartPolicy(max_restarts=2, backoff_s=0.0))  # type: ignore[arg-type]
    supervisor.start()
    supervisor.poll()
    assert [c.args for c in group.started] == [["scheduler"]]  # running: nothing to do
    for restart in (1, 2):
        group.started[-1].process.returncode = -9  # SIGKILL
        assert not supervisor.down
        supervisor.poll()
        assert group.started[-1].args == ["scheduler", "--resume"]
        assert supervisor.restarts == restart
    group.started[-1].process.returncode = 1
    supervisor.poll()
    assert len(group.started) == 3  # the budget is spent: no third restart
    assert supervisor.down


def test_the_restart_waits_for_its_backoff() -> None:
    group = FakeGroup()
    supervisor = ServiceSupervisor(group, "scheduler", _args, RestartPolicy(backoff_s=60.0))  # type: ignore[arg-type]
    supervisor.start()
    group.started[-1].process.returncode = -9
    supervisor.poll()
    supervisor.poll()
    assert len(group.started) == 1  # due in a minute
    assert not supervisor.down  # a restart is pending
    assert RestartPolicy(backoff_s=0.5, max_backoff_s=3.0).delay(0) == 0.5
    assert RestartPolicy(backoff_s=0.5, max_backoff_s=3.0).delay(5) == 3.0
