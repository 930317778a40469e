"""The warm interpreter: roles forked from the launcher's forkserver behave as spawned ones do (their own
session, their command line in ps, their log, their exit code), and a broken warm interpreter falls back to
spawning."""

from __future__ import annotations

import os
import signal
import socket
from pathlib import Path

import pytest

from pogrl.services.runtime.processes import ProcessGroup
from pogrl.services.runtime.warm import warm_context, with_parent
from tests.integration.processes import cmdline, wait_for


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def listening(port: int) -> bool:
    with socket.socket() as sock:
        return sock.connect_ex(("127.0.0.1", port)) == 0


def parent_of(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


def test_the_parent_pid_names_the_warm_interpreter() -> None:
    assert with_parent(["actor", "--index", "1", "--parent-pid", "7", "--restart", "2"], 99) == [
        "actor", "--index", "1", "--parent-pid", "99", "--restart", "2"]
    assert with_parent(["learner"], 99) == ["learner", "--parent-pid", "99"]


@pytest.fixture(scope="module")
def warm() -> object:
    context = warm_context()
    if context is None:
        pytest.skip("this platform has no forkserver")
    return context


def test_a_forked_role_runs_in_its_own_session_under_its_command_line_and_stops_on_sigterm(
        tmp_path: Path, warm: object) -> None:
    port = free_port()
    group = ProcessGroup(tmp_path / "logs", warm=warm)  # type: ignore[arg-type]
    child = group.start("router", ["router", "--listen", f"tcp/127.0.0.1:{port}"], warm=True)
    try:
        wait_for(lambda: listening(port), 60, "the forked router to listen")
        pid = child.process.pid
        assert child.warm
        assert os.getsid(pid) == pid  # a session of its own, as start_new_session gives a spawned role
        assert parent_of(pid) != os.getpid()  # forked by the warm interpreter, not by this process
        words = cmdline(pid).split()
        assert words[1:4] == ["-m", "pogrl.cli.main", "router"]
        assert words[words.index("--parent-pid") + 1] == str(parent_of(pid))
        assert child.process.poll() is None
    finally:
        group.stop_all()
    assert child.process.returncode == 0
    assert not listening(port)


def test_a_forked_role_exit_code_and_output_reach_the_launcher(tmp_path: Path, warm: object) -> None:
    group = ProcessGroup(tmp_path / "logs", warm=warm)  # type: ignore[arg-type]
    child = group.start("bad", ["no-such-command"], warm=True)
    try:
        assert child.process.wait(timeout=60) == 2  # typer's usage error
    finally:
        group.stop_all()
    assert "No such command" in (tmp_path / "logs" / "bad.log").read_text()


class BrokenContext:
    """A warm interpreter that died: starting a process through it fails as the forkserver's socket does."""

    def Process(self, **kwargs: object) -> object:  # noqa: N802  (multiprocessing's name)
        raise ConnectionRefusedError("the forkserver is gone")


def test_a_broken_warm_interpreter_falls_back_to_spawning(tmp_path: Path) -> None:
    group = ProcessGroup(tmp_path / "logs", warm=BrokenContext())  # type: ignore[arg-type]
    first = group.start("bad", ["no-such-command"], warm=True)
    second = group.start("bad-again", ["no-such-command"], warm=True)
    try:
        assert first.process.wait(timeout=60) == 2
        assert second.process.wait(timeout=60) == 2
    finally:
        group.stop_all()
    assert not first.warm
    assert not second.warm
    assert group.warm is None  # given up after the first failure
    assert "No such command" in (tmp_path / "logs" / "bad.log").read_text()


def test_a_killed_forked_role_reports_the_signal(tmp_path: Path, warm: object) -> None:
    port = free_port()
    group = ProcessGroup(tmp_path / "logs", warm=warm)  # type: ignore[arg-type]
    child = group.start("router", ["router", "--listen", f"tcp/127.0.0.1:{port}"], warm=True)
    try:
        wait_for(lambda: listening(port), 60, "the forked router to listen")
        child.process.kill()
        child.process.wait(timeout=30)
    finally:
        group.stop_all()
    assert child.process.returncode == -signal.SIGKILL
