"""Child processes of a launcher: started in their own session, stopped in order, never left behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

# A launcher's own bus credentials are not its children's: each child gets its own through `child_env`.
PRIVATE_ENV = ("POGRL_BUS_USER", "POGRL_BUS_PASSWORD")


@dataclass
class Child:
    name: str
    process: subprocess.Popen[bytes]
    log: IO[bytes]


@dataclass
class ProcessGroup:
    log_dir: Path
    children: list[Child] = field(default_factory=list)
    child_env: Callable[[str], Mapping[str, str]] | None = None  # child name -> variables of its own

    def start(self, name: str, args: list[str]) -> Child:
        """`python -m pogrl.cli.main ARGS` with output to log_dir/NAME.log."""
        child = self._spawn(name, args)
        self.children.append(child)
        return child

    def replace(self, child: Child, args: list[str]) -> Child:
        """Start `args` under the name of an exited child, in its place (a restarted router stays first)."""
        child.log.close()
        index = self.children.index(child)
        self.children[index] = self._spawn(child.name, args)
        return self.children[index]

    def _spawn(self, name: str, args: list[str]) -> Child:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        log = (self.log_dir / f"{name}.log").open("ab")
        env = {k: v for k, v in os.environ.items() if k not in PRIVATE_ENV}
        env.update(OMP_NUM_THREADS="1", PYTHONUNBUFFERED="1", **(self.child_env(name) if self.child_env else {}))
        command = [sys.executable, "-m", "pogrl.cli.main", *args, "--parent-pid", str(os.getpid())]
        process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                   env=env, start_new_session=True)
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
