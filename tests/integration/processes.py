"""Helpers for tests that run `pogrl` as real processes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path


def pogrl_command(*args: str) -> list[str]:
    return [sys.executable, "-m", "pogrl.cli.main", *args]


def train_command(*args: str) -> list[str]:
    """`pogrl train ARGS` without the progress bar and the API (tests pick their own ports)."""
    return pogrl_command("train", *args, "--no-progress", "--no-api")


def _status(pid: int | str) -> dict[str, str]:
    """Fields of /proc/PID/status; empty when the process is gone."""
    try:
        lines = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:
        return {}
    return {key: value.strip() for key, _, value in (line.partition(":") for line in lines)}


def _running(status: dict[str, str]) -> bool:
    return bool(status) and not status.get("State", "").startswith("Z")


def _pids() -> list[int]:
    return [int(entry.name) for entry in Path("/proc").iterdir() if entry.name.isdigit()]


def processes_mentioning(text: str) -> list[int]:
    """PIDs of live processes whose command line contains `text` (this test process excluded)."""
    found = []
    for pid in _pids():
        try:
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if pid != os.getpid() and text in cmdline and _running(_status(pid)):
            found.append(pid)
    return found


def children_of(pid: int) -> list[int]:
    """PIDs of the live direct children of `pid`."""
    return [child for child in _pids() if (s := _status(child)).get("PPid") == str(pid) and _running(s)]


def descendants_of(pid: int) -> list[int]:
    """PIDs of the live processes below `pid` (children, theirs, and so on)."""
    parents = {child: s.get("PPid") for child in _pids() if _running(s := _status(child))}
    found, frontier = [], [str(pid)]
    while frontier:
        below = [child for child, parent in parents.items() if parent in frontier]
        found += below
        frontier = [str(child) for child in below]
    return found


def role_processes(pid: int) -> list[int]:
    """The roles a launcher `pid` runs (`python -m pogrl.cli.main ROLE` in their command lines): spawned by it, or
    forked from its warm interpreter, which shows them under the same command line."""
    return [child for child in descendants_of(pid) if "-m pogrl.cli.main " in cmdline(child)]


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def alive(pids: list[int]) -> list[int]:
    """The PIDs of `pids` that still run (zombies count as gone)."""
    return [pid for pid in pids if _running(_status(pid))]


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


def interrupt(launcher: subprocess.Popen[bytes], timeout: float = 120) -> None:
    """Ctrl-C a launcher that is still running and wait for it (cleanup after a test, not an assertion)."""
    if launcher.poll() is None:
        launcher.send_signal(signal.SIGINT)
        launcher.wait(timeout=timeout)


def stop_all(procs: Sequence[subprocess.Popen[bytes]], timeout: float = 30) -> None:
    """SIGTERM every process still running, newest first, and wait until none is left."""
    for proc in reversed(procs):
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
    for proc in procs:
        proc.wait(timeout=timeout)
    wait_for(lambda: alive([p.pid for p in procs]) == [], timeout, "every process to exit")
