"""A run's status from its files (config.yaml, metrics.jsonl, summary.json), for `pogrl dashboard RUN_DIR`:
the API's app and dashboard over a StatusAggregator fed by the learner's records on disk instead of the bus.

The files are read again on each request (only what was appended since), so a running run's dashboard moves.
A line that is not a JSON record with an iteration is counted under `rejected`, never raised.
"""

from __future__ import annotations

import dataclasses
import json
import math
import threading
from pathlib import Path
from typing import Any

from pogrl.learner.artifacts import METRICS_FILE, SUMMARY_FILE
from pogrl.services.config.settings import RunConfig, load_config
from pogrl.services.roles.api.aggregator import Rate, Snapshot, StatusAggregator
from pogrl.services.roles.api.app import create_app
from pogrl.services.roles.api.context import ApiContext
from pogrl.services.roles.api.metrics import ApiMetrics
from pogrl.services.roles.api.server import HttpServer
from pogrl.services.roles.api.settings import ApiSettings, check_bind

CONFIG_FILE = "config.yaml"  # as `pogrl train` writes it into the run directory


class RunDirError(ValueError):
    """The directory is not a run directory."""


def load_run_config(run_dir: Path) -> RunConfig:
    """The run's own config; RunDirError when RUN_DIR has none (ConfigError when it is invalid)."""
    if not run_dir.is_dir():
        raise RunDirError(f"{run_dir} is not a directory")
    path = run_dir / CONFIG_FILE
    if not path.is_file():
        raise RunDirError(f"{run_dir} holds no {CONFIG_FILE}: not a run directory of `pogrl train`")
    return load_config(path)


def numeric_record(raw: dict[str, Any]) -> dict[str, float | None]:
    """The numbers of a metrics.jsonl record, as the learner publishes them (non-finite ones as None)."""
    record: dict[str, float | None] = {}
    for name, value in raw.items():
        if value is None:
            record[name] = None
        elif isinstance(value, int | float):
            record[name] = float(value) if math.isfinite(value) else None
    return record


def _number(value: Any, default: float) -> float:
    if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value):
        return float(value)
    return default


class FileAggregator(StatusAggregator):
    """A StatusAggregator whose records, timeline and counters come from the run directory."""

    def __init__(self, run_dir: Path, config: RunConfig, **kwargs: Any) -> None:
        super().__init__(config, **kwargs)
        self.run_dir = run_dir
        self.summary: dict[str, Any] | None = None
        self._offset = 0
        self._partial = b""  # the end of a line the learner is still writing
        self._epoch_at_zero: float | None = None  # the epoch time of time/wall_s == 0
        self._rates = (Rate(self.rate_window_s), Rate(self.rate_window_s))  # samples, iterations

    # -- reading the files -------------------------------------------------------------------------

    def refresh(self) -> None:
        self._read_metrics()
        self._read_summary()

    def _reset(self) -> None:
        """metrics.jsonl shrank (a resume truncated it): read it again from the start."""
        self.records.clear()
        self.timeline.clear()
        self._offset, self._partial, self._epoch_at_zero = 0, b"", None
        self._rates = (Rate(self.rate_window_s), Rate(self.rate_window_s))

    def _read_metrics(self) -> None:
        path = self.run_dir / METRICS_FILE
        try:
            stat = path.stat()
            if stat.st_size < self._offset:
                self._reset()
            if stat.st_size == self._offset:
                return
            with path.open("rb") as handle:
                handle.seek(self._offset)
                data = handle.read()
        except OSError:
            return  # not written yet
        self._offset += len(data)
        self.last_message = stat.st_mtime
        lines = (self._partial + data).split(b"\n")
        self._partial = lines.pop()
        parsed = [r for r in (self._parse(line) for line in lines if line.strip()) if r is not None]
        if parsed and self._epoch_at_zero is None:
            self._epoch_at_zero = stat.st_mtime - _number(parsed[-1].get("time/wall_s"), 0.0)
        for record in parsed:
            self._ingest(record, stat.st_mtime)

    def _parse(self, line: bytes) -> dict[str, float | None] | None:
        try:
            raw = json.loads(line)
        except ValueError:
            raw = None
        record = numeric_record(raw) if isinstance(raw, dict) else {}
        if record.get("iteration") is None:
            self.rejections["malformed_record"] += 1
            return None
        return record

    def _time(self, record: dict[str, float | None], fallback: float) -> float:
        wall = record.get("time/wall_s")
        if record.get("time") is not None:
            return float(record["time"] or 0.0)
        if wall is not None and self._epoch_at_zero is not None:
            return self._epoch_at_zero + wall
        return fallback

    def _ingest(self, record: dict[str, float | None], fallback_time: float) -> None:
        iteration = int(record["iteration"] or 0)
        if self.records and iteration <= self.records[-1]["iteration"]:
            return
        t = self._time(record, fallback_time)
        if self.records:
            t = max(t, float(self.records[-1]["time"]))  # a resumed learner's clock restarts
        self._on_metrics(iteration, t, record)
        samples = _number(record.get("global_samples"), 0.0)
        samples_rate, updates_rate = self._rates
        samples_rate.add(t, samples)
        updates_rate.add(t, iteration)
        per_s = samples_rate.per_second()
        self.timeline.append({
            "time": t, "global_samples": int(samples), "iteration": iteration,
            "p_partial": _number(record.get("mix/p_partial"), 0.0),
            "env_steps_per_s": per_s,  # the files hold no actor stats: every accepted sample was an env step
            "samples_per_s": per_s, "updates_per_s": updates_rate.per_second(),
        })

    def _read_summary(self) -> None:
        path = self.run_dir / SUMMARY_FILE
        try:
            summary = json.loads(path.read_text())
        except FileNotFoundError:
            return
        except (OSError, ValueError):
            self.rejections["malformed_summary"] += 1
            return
        if isinstance(summary, dict):
            self.summary = summary
        else:
            self.rejections["malformed_summary"] += 1

    # -- output ----------------------------------------------------------------------------------

    def metrics_since(self, since: int, limit: int) -> list[dict[str, Any]]:
        self.refresh()
        return super().metrics_since(since, limit)

    def timeline_since(self, since: float, limit: int) -> list[dict[str, Any]]:
        self.refresh()
        return super().timeline_since(since, limit)

    def snapshot(self, now: float | None = None) -> Snapshot:
        self.refresh()
        base = super().snapshot(now)
        last: dict[str, Any] = self.records[-1] if self.records else {}
        summary = self.summary or {}

        def value(summary_key: str, record_key: str, default: float) -> float:
            return _number(summary.get(summary_key), _number(last.get(record_key), default))

        phase = "done" if self.summary is not None else ("training" if self.records else "waiting")
        running = phase == "training"
        samples_rate, updates_rate = self._rates
        iteration = int(value("iterations", "iteration", 0))
        p_partial = last.get("mix/p_partial")
        return dataclasses.replace(
            base, phase=phase, global_samples=int(value("global_samples", "global_samples", 0)),
            target_samples=int(_number(summary.get("steps"), self.config.steps)), iteration=iteration,
            policy_version=int(value("policy_version", "policy_version", iteration)),
            p_partial=p_partial if p_partial is not None else _optional(summary.get("p_partial_final")),
            samples_per_s=samples_rate.per_second(base.time) if running else 0.0,
            updates_per_s=updates_rate.per_second(base.time) if running else 0.0,
            env_steps_per_s=samples_rate.per_second(base.time) if running else 0.0,
            episodes=int(value("episodes", "episodes", 0)),
            return_last40=_optional(summary.get("return_last40", last.get("return_last40"))),
            dropped=self._dropped(summary, last), duplicates=int(value("duplicates", "duplicates", 0)))

    @staticmethod
    def _dropped(summary: dict[str, Any], last: dict[str, Any]) -> dict[str, int]:
        dropped = summary.get("dropped")
        if isinstance(dropped, dict):
            return {str(k): int(_number(v, 0)) for k, v in dropped.items()}
        return {k.removeprefix("dropped/"): int(_number(v, 0)) for k, v in last.items() if k.startswith("dropped/")}


def _optional(value: Any) -> float | None:
    number = _number(value, math.nan)
    return None if math.isnan(number) else number


def _no_bus(key: str, payload: bytes) -> None:
    raise RuntimeError("a run served from its files has no bus to publish on")


class RunDirService:
    """`pogrl dashboard RUN_DIR`: the API's app over a run directory, read-only (no token, so no control)."""

    def __init__(self, run_dir: Path, settings: ApiSettings | None = None) -> None:
        self.settings = settings or ApiSettings()
        check_bind(self.settings.host, None)
        config = load_run_config(run_dir)
        metrics = ApiMetrics()
        aggregator = FileAggregator(run_dir, config, history=self.settings.history,
                                    rate_window_s=self.settings.rate_window_s, observer=metrics)
        self.context = ApiContext(config, self.settings, None, aggregator, _no_bus, metrics)
        self.app = create_app(self.context)
        self.http: HttpServer | None = None

    def start(self) -> str:
        self.http = HttpServer(self.app, self.settings.host, self.settings.port)
        self.http.start()
        return self.http.url

    def stop(self) -> None:
        if self.http is not None:
            self.http.stop()
            self.http = None

    def run(self, stop: threading.Event, on_start: Any = None) -> None:
        url = self.start()
        try:
            if on_start is not None:
                on_start(url)
            stop.wait()
        finally:
            self.stop()
