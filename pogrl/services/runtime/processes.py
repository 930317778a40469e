"""Child processes of a launcher: started in their own session, stopped in order, never left behind."""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from multiprocessing.context import ForkServerContext
from pathlib import Path
from typing import IO, Protocol

from pogrl.services.runtime.warm import CLI_MODULE, WarmProcess

log_warning = logging.getLogger("pogrl").warning

# A launcher's own bus credentials are not its children's: each child gets its own through `child_env`.
PRIVATE_ENV = ("POGRL_BUS_USER", "POGRL_BUS_PASSWORD")


class RoleProcess(Protocol):
    """What a ProcessGroup needs of a child: `subprocess.Popen`'s interface, which WarmProcess also has."""

    pid: int

    @property
    def returncode(self) -> int | None: ...

    def poll(self) -> int | None: ...

    def wait(self, timeout: float | None = None) -> int: ...

    def send_signal(self, sig: int) -> None: ...

    def kill(self) -> None: ...


@dataclass
class Child:
    name: str
    process: RoleProcess
    log: IO[bytes]
    warm: bool = False  # forked from the warm interpreter (a replacement is too)


@dataclass
class ProcessGroup:
    log_dir: Path
    children: list[Child] = field(default_factory=list)
    child_env: Callable[[str], Mapping[str, str]] | None = None  # child name -> variables of its own
    warm: ForkServerContext | None = None  # where `start(..., warm=True)` forks from (warm.py); None: spawn

    def start(self, name: str, args: list[str], warm: bool = False) -> Child:
        """`pogrl ARGS` with output to log_dir/NAME.log: a new interpreter (`python -m pogrl.cli.main ARGS`), or
        with `warm` (and a warm interpreter in the group) a fork of the warm interpreter."""
        child = self._spawn(name, args, warm)
        self.children.append(child)
        return child

    def replace(self, child: Child, args: list[str]) -> Child:
        """Start `args` under the name of an exited child, in its place (a restarted router stays first)."""
        child.log.close()
        index = self.children.index(child)
        self.children[index] = self._spawn(child.name, args, child.warm)
        return self.children[index]

    def _spawn(self, name: str, args: list[str], warm: bool) -> Child:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        path = self.log_dir / f"{name}.log"
        log = path.open("ab")
        env = {k: v for k, v in os.environ.items() if k not in PRIVATE_ENV}
        env.update(OMP_NUM_THREADS="1", PYTHONUNBUFFERED="1", **(self.child_env(name) if self.child_env else {}))
        args = [*args, "--parent-pid", str(os.getpid())]
        if warm and self.warm is not None:
            try:
                return Child(name, WarmProcess(self.warm, name, args, path, env), log, warm=True)
            except (OSError, EOFError) as error:  # the warm interpreter failed (its import error is on stderr)
                log_warning("the warm interpreter failed (%r); %s and later roles start cold", error, name)
                self.warm = None
        process = subprocess.Popen([sys.executable, "-m", CLI_MODULE, *args], stdout=log, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL, env=env, start_new_session=True)
        return Child(name, process, log)

    def exited(self) -> list[Child]:
        return [c for c in self.children if c.process.poll() is not None]

    def stop_all(self, grace_s: float = 10.0) -> None:
        """SIGTERM to the services, then to the first child (the router they talk through);
        SIGKILL whatever outlives its grace period."""
        services, first = self.children[1:], self.children[:1]
        for group in (services, first):
            for child in group:
                if child.process.poll() is None:
                    child.process.send_signal(signal.SIGTERM)
            _wait(group, grace_s)
            for child in group:
                if child.process.poll() is None:
                    child.process.kill()
            _wait(group, grace_s)
        for child in self.children:
            child.log.close()


def _wait(children: list[Child], timeout: float) -> None:
    deadline = time.monotonic() + timeout
    for child in children:
        try:
            child.process.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            return
