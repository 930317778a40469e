"""Run a grid: every cell through the same services as `pogrl train`, several at a time, resumable.

By default each cell is `python -m pogrl.cli.main train --config DIR/config.yaml --run-dir DIR
--no-progress --no-api` (train_processes: router, scheduler, learner and actors as processes), up to
`parallel` cells at once, so parallel runs share no interpreter. `in_process` runs the cells one
after another with `train_in_process` in this process (tests, debugging).

A cell is finished when its directory holds summary.json and a config.yaml equal to the cell's
config; finished cells are skipped. An incomplete one is started again from scratch, or with
`resume` from its checkpoint.pt (a SAC run only when its replay.pt was saved too, see
`sac.replay_checkpoint_every`; without it the run restarts). A finished run whose config no longer matches the
grid is moved aside to `seed-N.stale-K` (nothing is deleted that finished) and run again.
"""

from __future__ import annotations

import json
import os
import queue
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import yaml
from tqdm import tqdm

from pogrl.experiments.grid import CELLS_FILE, GRID_FILE, Cell
from pogrl.experiments.schema import GridConfig
from pogrl.learner.artifacts import METRICS_FILE, SUMMARY_FILE
from pogrl.learner.checkpoint import CHECKPOINT_FILE, REPLAY_FILE
from pogrl.services.config.settings import ConfigError, RunConfig, dump_config, load_config

CONFIG_FILE = "config.yaml"
LOG_FILE = "train.log"  # the child's stdout and stderr
STOP_GRACE_S = 30.0  # after SIGINT, how long a child has to stop its services before SIGKILL
REFRESH_S = 1.0  # progress refresh period while waiting for a child (not a delay: runs end it early)


class CellState(Enum):
    DONE = "done"  # summary.json and a matching config: skipped
    RESUME = "resume"  # incomplete, checkpoint present, resume asked for
    FRESH = "fresh"  # nothing there, or incomplete: started from scratch
    RESTART = "restart"  # incomplete SAC run with no saved replay: resuming it would refill an empty
    # replay mid-run, another experiment than an uninterrupted one, so it starts from scratch
    STALE = "stale"  # finished with another config: moved aside, started from scratch


def _same_config(run_dir: Path, config: RunConfig) -> bool:
    try:
        stored = load_config(run_dir / CONFIG_FILE)
    except (OSError, ConfigError, yaml.YAMLError):
        return False
    return stored.model_dump(mode="json") == config.model_dump(mode="json")


def _finished(run_dir: Path) -> bool:
    try:
        summary = json.loads((run_dir / SUMMARY_FILE).read_text())
    except (OSError, ValueError):
        return False
    return isinstance(summary, dict)


def cell_state(run_dir: Path, config: RunConfig, resume: bool) -> CellState:
    """What running this cell means given what its directory holds."""
    if not run_dir.exists():
        return CellState.FRESH
    same = _same_config(run_dir, config)
    if _finished(run_dir):
        return CellState.DONE if same else CellState.STALE
    if resume and same and (run_dir / CHECKPOINT_FILE).exists():
        return CellState.RESUME if resumable(run_dir, config) else CellState.RESTART
    return CellState.FRESH


def resumable(run_dir: Path, config: RunConfig) -> bool:
    """Whether resuming continues the same experiment: an off-policy run also needs its replay saved."""
    return not config.off_policy or (config.replay_checkpoint_every > 0 and (run_dir / REPLAY_FILE).exists())


def _set_aside(run_dir: Path) -> Path:
    k = 1
    while (target := run_dir.with_name(f"{run_dir.name}.stale-{k}")).exists():
        k += 1
    run_dir.rename(target)
    return target


def prepare(run_dir: Path, config: RunConfig, state: CellState) -> None:
    """Leave the directory ready for the run: moved aside, wiped or kept (resume)."""
    if state is CellState.STALE:
        _set_aside(run_dir)
    elif state in (CellState.FRESH, CellState.RESTART) and run_dir.exists():
        shutil.rmtree(run_dir)  # an incomplete run: its metrics would be appended to
    run_dir.mkdir(parents=True, exist_ok=True)
    if state is not CellState.RESUME:
        dump_config(config, run_dir / CONFIG_FILE)


def still_to_run(item: CellResult, out: Path, resume: bool) -> bool:
    """Look at the cell's directory again just before starting it: a run that finished since the grid
    was read (another runner, or a run copied in) is skipped instead of wiped."""
    item.state = cell_state(out / item.cell.path, item.cell.config, resume)
    if item.state is CellState.DONE:
        item.status = "skipped"
        return False
    return True


def train_command(run_dir: Path, resume: bool) -> list[str]:
    """The child for one cell: `pogrl train` on its config (or resuming its directory)."""
    where = ["--resume", str(run_dir)] if resume else ["--config", str(run_dir / CONFIG_FILE)]
    return [sys.executable, "-m", "pogrl.cli.main", "train", *where, "--run-dir", str(run_dir),
            "--no-progress", "--no-api"]


def last_samples(run_dir: Path) -> int:
    """global_samples of the newest metrics line (0 when none yet); reads only the file's tail."""
    path = run_dir / METRICS_FILE
    try:
        with path.open("rb") as handle:
            handle.seek(0, os.SEEK_END)
            size = handle.tell()
            handle.seek(max(0, size - 8192))
            lines = handle.read().decode(errors="replace").splitlines()
    except OSError:
        return 0
    for line in reversed(lines):
        try:
            return int(json.loads(line).get("global_samples", 0))
        except (ValueError, AttributeError, TypeError):
            continue
    return 0


@dataclass
class CellResult:
    cell: Cell
    state: CellState
    status: str  # "skipped", "finished", "failed", "interrupted", "pending"
    detail: str = ""
    wall_s: float = 0.0


@dataclass
class GridResult:
    out: Path
    results: list[CellResult] = field(default_factory=list)

    def count(self, status: str) -> int:
        return sum(1 for r in self.results if r.status == status)

    @property
    def failed(self) -> list[CellResult]:
        return [r for r in self.results if r.status in ("failed", "interrupted")]


def write_grid_files(grid: GridConfig, cells: Sequence[Cell], out: Path) -> None:
    """The grid as given and the expanded cells, for `pogrl report` and for a later resume.

    Cells listed by an earlier run of the same experiment (same name) into this directory stay
    listed: a grid narrowed to a few cells and run into it adds to the experiment, it does not hide
    the rest of it from the report.
    """
    out.mkdir(parents=True, exist_ok=True)
    (out / GRID_FILE).write_text(yaml.safe_dump(grid.model_dump(mode="json"), sort_keys=False))
    listed = [cell.record() for cell in cells]
    paths = {record["path"] for record in listed}
    kept = [r for r in _earlier_cells(out, grid.name) if r["path"] not in paths]
    records = {"name": grid.name, "cells": listed + kept}
    tmp = out / (CELLS_FILE + ".tmp")
    tmp.write_text(json.dumps(records, indent=2) + "\n")
    os.replace(tmp, out / CELLS_FILE)


def _earlier_cells(out: Path, name: str) -> list[dict[str, Any]]:
    try:
        earlier = json.loads((out / CELLS_FILE).read_text())
    except (OSError, ValueError):
        return []
    if not isinstance(earlier, dict) or earlier.get("name") != name or not isinstance(earlier.get("cells"), list):
        return []
    return [r for r in earlier["cells"] if isinstance(r, dict) and isinstance(r.get("path"), str)]


def _tail(path: Path, chars: int = 2000) -> str:
    try:
        return path.read_text(errors="replace")[-chars:]
    except OSError:
        return ""


class _Child:
    """One cell's `pogrl train` process, waited on by a thread that reports to a queue."""

    def __init__(self, result: CellResult, run_dir: Path, done: queue.Queue[_Child]) -> None:
        self.result, self.run_dir = result, run_dir
        self.started = time.monotonic()
        env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONUNBUFFERED="1")
        self.log = (run_dir / LOG_FILE).open("ab")
        # its own session: a terminal's Ctrl-C reaches only the runner, which stops each child in order
        self.process = subprocess.Popen(train_command(run_dir, result.state is CellState.RESUME), stdout=self.log,
                                        stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env,
                                        start_new_session=True)
        self._thread = threading.Thread(target=self._wait, args=(done,), daemon=True)
        self._thread.start()

    def _wait(self, done: queue.Queue[_Child]) -> None:
        self.process.wait()
        done.put(self)

    def stop(self) -> None:
        """SIGINT (the launcher stops its services and exits 130); SIGKILL after the grace period."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()

    def close(self) -> None:
        self.log.close()


RunCell = Callable[[RunConfig, Path, bool], dict[str, Any]]


def _in_process(config: RunConfig, run_dir: Path, resume: bool) -> dict[str, Any]:
    from pogrl.services.runtime.launcher import train_in_process

    return train_in_process(config, run_dir, progress=False, resume=resume)


def run_grid(
    grid: GridConfig,
    cells: Sequence[Cell],
    out: Path,
    parallel: int = 1,
    in_process: bool = False,
    resume: bool = False,
    progress: bool = True,
    run_cell: RunCell | None = None,
    retries: int = 1,
    listed: Sequence[Cell] | None = None,
) -> GridResult:
    """Run every unfinished cell; returns each cell's outcome. Ctrl-C stops every child, then re-raises.

    `run_cell` replaces the in-process runner (tests); it implies in_process. A failed cell is
    started again from scratch up to `retries` times (a service that could not start on a busy
    machine is the usual cause); the last failure is what the result reports. `listed` is the whole
    grid when `cells` is a selection of it (`--only`): cells.json lists all of it for the report.
    """
    if parallel < 1:
        raise ValueError("parallel must be at least 1")
    if (in_process or run_cell is not None) and parallel > 1:
        raise ValueError("in-process runs share one interpreter and torch's global state: use --parallel 1, "
                         "or leave out --in-process to run cells as processes")
    write_grid_files(grid, listed if listed is not None else cells, out)
    result = GridResult(out)
    for cell in cells:
        state = cell_state(out / cell.path, cell.config, resume)
        result.results.append(CellResult(cell, state, "skipped" if state is CellState.DONE else "pending"))
    todo = [r for r in result.results if r.status == "pending"]
    total = sum(r.cell.config.steps for r in result.results)
    bar = tqdm(total=total, disable=not progress, unit="step", unit_scale=True, desc=grid.name, dynamic_ncols=True)
    try:
        if in_process or run_cell is not None:
            _run_inline(result, todo, out, run_cell or _in_process, bar, retries, resume)
        else:
            _run_children(result, todo, out, parallel, bar, retries, resume)
    finally:
        bar.close()
    return result


def _show(bar: tqdm[Any], result: GridResult, running: dict[Path, CellResult] | None = None) -> None:
    ended = sum(r.cell.config.steps for r in result.results if r.status in ("skipped", "finished", "failed"))
    live = sum(min(last_samples(d), r.cell.config.steps) for d, r in (running or {}).items())
    bar.n = ended + live
    bar.set_postfix(done=result.count("finished") + result.count("skipped"), running=len(running or {}),
                    failed=result.count("failed"), left=result.count("pending"), refresh=False)
    bar.refresh()


def _run_inline(
    result: GridResult, todo: list[CellResult], out: Path, run_cell: RunCell, bar: tqdm[Any], retries: int,
    resume: bool,
) -> None:
    _show(bar, result)
    for item in todo:
        if not still_to_run(item, out, resume):
            _show(bar, result)
            continue
        for attempt in range(retries + 1):
            if attempt:
                item.state = CellState.FRESH
            run_dir = out / item.cell.path
            prepare(run_dir, item.cell.config, item.state)
            started = time.monotonic()
            try:
                run_cell(item.cell.config, run_dir, item.state is CellState.RESUME)
                item.status = "finished"
            except KeyboardInterrupt:
                item.status = "interrupted"
                raise
            except Exception as error:  # one failed cell does not stop the grid
                item.status, item.detail = "failed", f"{type(error).__name__}: {error}"
            finally:
                item.wall_s = time.monotonic() - started
            if item.status == "finished":
                break
        _show(bar, result)


def _run_children(
    result: GridResult, todo: list[CellResult], out: Path, parallel: int, bar: tqdm[Any], retries: int,
    resume: bool,
) -> None:
    done: queue.Queue[_Child] = queue.Queue()
    pending = list(todo)
    attempts = {id(item): 0 for item in todo}
    running: dict[Path, _Child] = {}
    try:
        while pending or running:
            while pending and len(running) < parallel:
                item = pending.pop(0)
                if attempts[id(item)] == 0 and not still_to_run(item, out, resume):
                    continue
                run_dir = out / item.cell.path
                prepare(run_dir, item.cell.config, item.state)
                item.status = "running"
                running[run_dir] = _Child(item, run_dir, done)
            _show(bar, result, {d: c.result for d, c in running.items()})
            try:
                child = done.get(timeout=REFRESH_S)
            except queue.Empty:
                continue
            running.pop(child.run_dir)
            child.close()
            item = child.result
            item.wall_s = time.monotonic() - child.started
            code = child.process.returncode
            if code == 0 and _finished(child.run_dir):
                item.status = "finished"
            else:
                item.status = "failed"
                item.detail = f"exit code {code}; last output:\n{_tail(child.run_dir / LOG_FILE)}"
                attempts[id(item)] += 1
                if attempts[id(item)] <= retries:
                    item.status, item.state = "pending", CellState.FRESH
                    pending.append(item)
        _show(bar, result)
    except BaseException:
        _stop_children(list(running.values()))
        for child in running.values():
            child.result.status = "interrupted"
        raise


def _stop_children(children: list[_Child]) -> None:
    for child in children:
        child.stop()
    deadline = time.monotonic() + STOP_GRACE_S
    for child in children:
        try:
            child.process.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            child.kill()
            child.process.wait()
    for child in children:
        child.close()
