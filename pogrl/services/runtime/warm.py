"""A warm interpreter for the roles that import torch (learner, actors).

A launcher starts multiprocessing's forkserver first thing, with `pogrl.services.runtime.preload` imported in
it (torch, gymnasium, the role services: seconds on a small machine). Each learner or actor is then forked from
that server in milliseconds instead of starting an interpreter and importing torch itself, so the imports are
paid once per launch, while the router starts, and a restarted role comes back at once. Roles without torch
(router, scheduler, API) start as plain processes.

A forked role is a new session with its output in its log file, the same as a spawned one (processes.py). Its
`--parent-pid` names the forkserver, which exits when the launcher does, so a role still stops when its
launcher is gone."""

from __future__ import annotations

import contextlib
import importlib
import multiprocessing
import os
import signal
import subprocess
import sys
from collections.abc import Mapping, Sequence
from multiprocessing import forkserver
from multiprocessing.context import ForkServerContext
from pathlib import Path

import setproctitle

from pogrl.learner import registry

CLI_MODULE = "pogrl.cli.main"  # the `pogrl` command, named as a spawned role's command line names it
PARENT_PID_FLAG = "--parent-pid"


def warm_context(modules: Sequence[str] = ()) -> ForkServerContext | None:
    """The forkserver context, its server started now with `modules` to import besides the common ones (this
    returns at once; the imports run in the server), or None where the platform has no forkserver. The server
    is the process's one: a second launch in the same process reuses it as it is."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return None
    context = multiprocessing.get_context("forkserver")
    assert isinstance(context, ForkServerContext)
    context.set_forkserver_preload(["pogrl.services.runtime.preload", CLI_MODULE, *modules])
    forkserver.ensure_running()
    return context


def start_early(algo: str | None) -> None:
    """Start the warm interpreter before the launcher has read its config (a command line without a config
    file, and without `warm_start` in its --set items, so its config keeps `warm_start: true`): its imports
    begin while the launcher's own go on. `algo`: the --algo option, whose agent it imports too."""
    try:
        modules = registry.get(algo).preload if algo else ()
    except registry.UnknownAlgorithmError:
        modules = ()  # the config check reports it
    warm_context(modules)


class WarmProcess:
    """A role forked from the warm interpreter, with the part of `subprocess.Popen`'s interface a
    ProcessGroup uses (poll, wait, send_signal, kill, pid, returncode)."""

    def __init__(self, context: ForkServerContext, name: str, args: list[str], log_path: Path,
                 env: Mapping[str, str]) -> None:
        self.args = args
        self._process = context.Process(target=run_role, args=(name, args, str(log_path), dict(env), os.getcwd()),
                                        name=name)
        self._process.start()
        assert self._process.pid is not None
        self.pid: int = self._process.pid

    @property
    def returncode(self) -> int | None:
        return self._process.exitcode

    def poll(self) -> int | None:
        return self._process.exitcode

    def wait(self, timeout: float | None = None) -> int:
        self._process.join(timeout)
        code = self._process.exitcode
        if code is None:
            raise subprocess.TimeoutExpired(self.args, timeout or 0.0)
        return code

    def send_signal(self, sig: int) -> None:
        if self.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, sig)

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)


def run_role(name: str, args: list[str], log_path: str, env: dict[str, str], cwd: str) -> None:
    """The forked child: a session of its own, the command line of a spawned role in ps (`python -m
    pogrl.cli.main ARGS`), stdin from /dev/null, output to `log_path`, the environment and working directory a
    spawned role gets (`env` in full, its PYTHONPATH on sys.path: the server's interpreter started with the
    launcher's at that time), then `pogrl ARGS` (its SystemExit is the process's exit code)."""
    os.setsid()
    release_forkserver()
    args = with_parent(args, os.getppid())
    setproctitle.setproctitle(" ".join([sys.executable, "-m", CLI_MODULE, *args]))
    os.chdir(cwd)
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    log = os.open(log_path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    os.dup2(log, 1)
    os.dup2(log, 2)
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            stream.reconfigure(line_buffering=True, write_through=True)  # type: ignore[union-attr]
    os.environ.clear()
    os.environ.update(env)
    for entry in reversed(env.get("PYTHONPATH", "").split(os.pathsep)):
        if entry and entry not in sys.path:
            sys.path.insert(0, entry)
    app = importlib.import_module(CLI_MODULE).app
    app(args, prog_name="pogrl")


def with_parent(args: list[str], parent_pid: int) -> list[str]:
    """`args` with `--parent-pid` naming `parent_pid` (the forkserver, whose life is the launcher's)."""
    if PARENT_PID_FLAG in args:
        at = args.index(PARENT_PID_FLAG)
        return [*args[:at], PARENT_PID_FLAG, str(parent_pid), *args[at + 2:]]
    return [*args, PARENT_PID_FLAG, str(parent_pid)]


def release_forkserver() -> None:
    """Close this child's end of the forkserver's liveness pipe. multiprocessing hands it to every child, so
    that the server outlives the last process that may still ask it for a fork; a role never does, and holding
    it would keep the server (and so the role, which watches its parent) alive after the launcher is gone."""
    server = getattr(forkserver, "_forkserver", None)
    fd = getattr(server, "_forkserver_alive_fd", None)
    if fd is not None:
        with contextlib.suppress(OSError):
            os.close(fd)
        server._forkserver_alive_fd = None  # type: ignore[union-attr]
