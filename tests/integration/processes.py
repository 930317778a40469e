"""Helpers for tests that run `pogrl` as real processes."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path


def pogrl_command(*args: str) -> list[str]:
    return [sys.executable, "-m", "pogrl.services.cli", *args]


def processes_mentioning(text: str) -> list[int]:
    """PIDs of live processes whose command line contains `text` (this test process excluded)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            state = next((line for line in (entry / "status").read_text().splitlines() if line.startswith("State:")), "")
        except OSError:
            continue
        if text in cmdline and "zombie" not in state:
            found.append(int(entry.name))
    return found


def children_of(pid: int) -> list[int]:
    """PIDs of the live direct children of `pid`."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            status = dict(line.split(":\t", 1) for line in (entry / "status").read_text().splitlines() if ":\t" in line)
        except OSError:
            continue
        if status.get("PPid", "").strip() == str(pid) and not status.get("State", "").startswith("Z"):
            found.append(int(entry.name))
    return found


def alive(pids: list[int]) -> list[int]:
    """The PIDs of `pids` that still run (zombies count as gone)."""
    result = []
    for pid in pids:
        try:
            state = next(line for line in Path(f"/proc/{pid}/status").read_text().splitlines() if line.startswith("State:"))
        except (OSError, StopIteration):
            continue
        if "Z" not in state.split()[1]:
            result.append(pid)
    return result


def wait_for(condition: Callable[[], bool], timeout: float, what: str, process: subprocess.Popen[bytes] | None = None,
             period: float = 0.1) -> None:
    """Poll `condition` until true; fail with `what` at the deadline or if `process` exits first."""
    deadline = time.monotonic() + timeout
    while not condition():
        if process is not None and process.poll() is not None:
            raise AssertionError(f"process exited with {process.returncode} while waiting for {what}")
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(period)  # polling period of a deadline wait, not a fixed delay
