"""The dashboard in headless Chromium: against a live API fed by a synthetic run on a MemoryBus, and served
by `pogrl dashboard RUN_DIR` from a finished run's files.

Set POGRL_DOCS_SCREENSHOT=1 to also copy the screenshot to docs/img/dashboard.png.
"""

from __future__ import annotations

import json
import os
import re
import select
import shutil
import subprocess
import sys
import threading
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import msgspec
import pytest

from pogrl.proto import Keys, LearnerMetrics
from pogrl.services.bus.memory import MemoryBus, MemoryHub
from pogrl.services.config.settings import RunConfig, build_config
from pogrl.services.roles.api.server import ApiService

from .cdp import Browser, find_chromium
from .run_files import ITERATIONS, N_MIX, record, write_run
from .synthetic import SyntheticRun

CHROMIUM = find_chromium()
DOCS_IMAGE = Path(__file__).resolve().parents[4] / "docs" / "img" / "dashboard.png"

pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="no Chromium at /usr/bin/chromium: install it with `apt-get install -y chromium`")


def diagnostics(i: int) -> dict[str, float]:
    """What a learner adds to a record: losses, entropy, KL (PPO's), the policy lag in updates (SAC's)."""
    return {"loss/policy": -0.01 * i, "loss/value": 50.0 / i, "policy/entropy": 0.69 - 0.01 * i,
            "policy/kl": 0.01 + 0.001 * i, "lag/updates_mean": 500.0 + i, "lag/updates_max": 1000.0 + i}


class DiagnosticsBus(MemoryBus):
    """A MemoryBus that adds the learner's diagnostics to the synthetic run's records on their way."""

    def publish(self, key: str, payload: bytes, *, reliable: bool = False) -> None:
        if key == Keys("run").learner_metrics:
            message = msgspec.msgpack.decode(payload, type=LearnerMetrics)
            record = {**message.record, **diagnostics(message.iteration)}
            payload = msgspec.msgpack.encode(msgspec.structs.replace(message, record=record))
        super().publish(key, payload, reliable=reliable)


def svg_points(browser: Browser, plot: str) -> int:
    return int(browser.evaluate(f"+document.querySelector('#plot-{plot} svg').dataset.points"))


def texts_outside_svg(browser: Browser, plot: str) -> list[str]:
    """The texts of a plot (ticks, labels, marks) whose box leaves the SVG's view box."""
    return list(browser.evaluate(f"""(() => {{
        const svg = document.querySelector('#plot-{plot} svg'), box = svg.viewBox.baseVal;
        return [...svg.querySelectorAll('text')].filter(t => {{
            const b = t.getBBox();
            return b.x < 0 || b.y < 0 || b.x + b.width > box.width || b.y + b.height > box.height;
        }}).map(t => t.textContent);
    }})()"""))


def check_returns_plot(browser: Browser) -> None:
    """Every view's curve drawn, "mixed" on top of "all" (drawn later, "all" dashed), N_MIX inside the plot."""
    series = browser.evaluate("[...document.querySelectorAll('#plot-returns polyline')].map(p => p.dataset.series)")
    assert set(series) >= {"all", "full", "mixed", "partial"}
    assert series.index("mixed") > series.index("all")
    assert browser.evaluate("document.querySelector('#plot-returns polyline[data-series=all]')"
                            ".getAttribute('stroke-dasharray')")
    assert browser.evaluate("document.querySelector('#plot-returns .mark text').textContent") == "N_MIX"
    label = browser.evaluate("(() => { const b = document.querySelector('#plot-returns .mark text').getBBox();"
                             " return [b.x, b.x + b.width]; })()")
    assert 0 <= label[0] < label[1] <= browser.evaluate("document.querySelector('#plot-returns svg')"
                                                        ".viewBox.baseVal.width")
    assert texts_outside_svg(browser, "returns") == []


def check_updates_scale(browser: Browser) -> None:
    """updates/s has a panel and a y scale of its own, fitted to it rather than to samples/s."""
    series = browser.evaluate("[...document.querySelectorAll('#plot-throughput polyline')].map(p => p.dataset.series)")
    assert "updates/s" not in series
    assert "samples/s" in series
    assert svg_points(browser, "updates") > 0
    top = float(browser.evaluate("+document.querySelector('#plot-updates svg').dataset.y1"))
    most = float(browser.evaluate("Math.max(...window.pogrlDashboard.points.map(p => p.updates_per_s))"))
    assert 0 < most <= top <= 1.1 * most
    assert float(browser.evaluate("+document.querySelector('#plot-throughput svg').dataset.y1")) > 10 * top


@pytest.fixture
def config() -> RunConfig:
    """The run the synthetic messages describe: the API believes no counter beyond its budget."""
    return build_config({"run_id": "run", "task": "cartpole", "obs": "guided", "steps": 16384, "n_mix": 4096})


def test_dashboard_plots_live_data_and_lists_actors(api: tuple[ApiService, str], hub: MemoryHub,
                                                    tmp_path: Path) -> None:
    assert CHROMIUM is not None
    _, url = api
    bus = DiagnosticsBus(hub)
    run = SyntheticRun(bus, actors=3, target_samples=16384, n_mix=4096)
    run.join_actors()
    stop = threading.Event()
    publisher = threading.Thread(target=run.run, args=(stop, 0.02, 16), name="synthetic-run")
    publisher.start()
    publisher.join()
    profile = tmp_path / "chromium-profile"
    profile.mkdir()
    browser = Browser(CHROMIUM, profile)
    try:
        browser.navigate(f"{url}/?refresh=250")
        browser.wait_for("window.pogrlDashboard && window.pogrlDashboard.refreshes > 0")
        assert browser.evaluate("window.pogrlDashboard.records.length") == 16
        points = browser.wait_for("+document.querySelector('#plot-returns svg').dataset.points")
        assert points >= 3 * 10
        check_returns_plot(browser)  # N_MIX (4096) is the last sample count: the mark is at the right edge
        assert svg_points(browser, "mixing") > 0
        assert svg_points(browser, "throughput") > 0
        check_updates_scale(browser)
        for panel in ("loss", "entropy", "kl", "value"):
            assert svg_points(browser, panel) == 16, panel
        assert svg_points(browser, "staleness") == 2 * 16  # mean and max
        assert browser.evaluate("document.getElementById('staleness').textContent") == "516 / 1016 updates"
        rows = browser.evaluate("[...document.querySelectorAll('#actors tbody tr')]"
                                ".map(r => [...r.cells].map(c => c.textContent))")
        assert [r[0] for r in rows] == ["actor-0", "actor-1", "actor-2"]
        assert all(r[1] == "node-a" and r[3] == "yes" for r in rows)
        # it refreshes itself: new iterations and a departed actor show up without a reload
        run.leave(2)
        publisher = threading.Thread(target=run.run, args=(stop, 0.02, 32), name="synthetic-run")
        publisher.start()
        publisher.join()
        browser.wait_for("window.pogrlDashboard.records.length === 32")
        browser.wait_for("document.querySelector('#actors tbody tr:nth-child(3)').className === 'dead'")
        assert browser.evaluate("document.getElementById('phase').textContent") == "training"
        assert browser.exceptions() == []
        shot = tmp_path / "dashboard.png"
        browser.screenshot(shot)
        assert shot.stat().st_size > 10_000
        if os.environ.get("POGRL_DOCS_SCREENSHOT") == "1":
            DOCS_IMAGE.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(shot, DOCS_IMAGE)
    finally:
        stop.set()
        browser.close()
        run.close()
        bus.close()


@pytest.fixture
def served_run(tmp_path: Path) -> Iterator[str]:
    """`pogrl dashboard RUN_DIR --port 0` on a finished run's directory: the URL it serves."""
    run_dir = write_run(tmp_path / "run")
    process = subprocess.Popen([sys.executable, "-m", "pogrl.cli.main", "dashboard", str(run_dir), "--port", "0"],
                               stderr=subprocess.PIPE, text=True)
    try:
        assert process.stderr is not None
        ready, _, _ = select.select([process.stderr], [], [], 60)  # the URL line, or EOF when it fails
        assert ready, "pogrl dashboard printed nothing in 60 s"
        line = process.stderr.readline()
        found = re.search(r"(http://127\.0\.0\.1:\d+)/", line)
        assert found, line + process.stderr.read()
        yield found.group(1)
    finally:
        process.terminate()
        assert process.wait(timeout=30) == 0


def get_json(url: str) -> Any:
    with urllib.request.urlopen(url, timeout=10) as response:
        return json.loads(response.read())


def test_the_dashboard_command_serves_a_finished_run_from_its_files(served_run: str, tmp_path: Path) -> None:
    assert CHROMIUM is not None
    status = get_json(f"{served_run}/api/v1/status")
    assert (status["run_id"], status["phase"], status["iteration"]) == ("done-run", "done", ITERATIONS)
    assert (status["global_samples"], status["target_samples"], status["n_mix"]) == (N_MIX, N_MIX, N_MIX)
    assert (status["episodes"], status["dropped"], status["duplicates"]) == (96, {"policy_lag": 8}, 1)
    assert status["return_last40"] == pytest.approx(record(ITERATIONS)["return_last40"])
    records = get_json(f"{served_run}/api/v1/metrics?since=20")["records"]
    assert [r["iteration"] for r in records] == [21, 22, 23, 24]
    assert records[-1]["loss/value"] == pytest.approx(50.0 / ITERATIONS)
    profile = tmp_path / "chromium-profile"
    profile.mkdir()
    browser = Browser(CHROMIUM, profile)
    try:
        browser.navigate(f"{served_run}/?refresh=250")
        browser.wait_for("window.pogrlDashboard && window.pogrlDashboard.refreshes > 0")
        assert browser.evaluate("window.pogrlDashboard.records.length") == ITERATIONS
        assert browser.evaluate("document.getElementById('phase').textContent") == "done"
        check_returns_plot(browser)
        check_updates_scale(browser)
        for panel in ("loss", "entropy", "value"):
            assert svg_points(browser, panel) > 0, panel
        assert svg_points(browser, "kl") == 0  # these records hold no policy/kl: the panel says so
        assert "no policy/kl" in browser.evaluate("document.querySelector('#plot-kl .empty').textContent")
        assert browser.exceptions() == []
    finally:
        browser.close()
