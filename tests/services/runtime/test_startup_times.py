"""Start-up: the summary's times to the first sample and update (the learner's wall clock less the launcher's
start), and a locally launched role whose session waits for a router that is still starting."""

from __future__ import annotations

import json
import os
import threading
from collections.abc import Callable
from pathlib import Path

import pytest
import zenoh

from pogrl.core import Bus
from pogrl.learner.artifacts import SUMMARY_FILE
from pogrl.services.bus.zenoh_bus import ZenohBus
from pogrl.services.config.settings import BusSettings
from pogrl.services.runtime.launcher import finish_summary, times_to_first
from pogrl.services.runtime.role import open_bus

DEADLINE_S = 30.0


def test_times_to_first_subtract_the_launchers_start_and_keep_what_never_came() -> None:
    summary = {"first_sample_at": 1005.25, "first_update_at": None}
    assert times_to_first(summary, 1000.0) == {"time_to_first_sample_s": 5.25, "time_to_first_update_s": None}
    assert times_to_first({}, 1000.0) == {"time_to_first_sample_s": None, "time_to_first_update_s": None}


def test_the_finished_summary_holds_the_times_to_first(tmp_path: Path) -> None:
    (tmp_path / SUMMARY_FILE).write_text(json.dumps({"wall_s": 9.0, "first_sample_at": 102.0,
                                                     "first_update_at": 104.5}))
    summary = finish_summary(tmp_path, 12.0, started_at=100.0)
    assert summary["time_to_first_sample_s"] == 2.0
    assert summary["time_to_first_update_s"] == 4.5
    assert json.loads((tmp_path / SUMMARY_FILE).read_text()) == summary


def test_without_a_start_the_summary_has_no_times_to_first(tmp_path: Path) -> None:
    (tmp_path / SUMMARY_FILE).write_text(json.dumps({"wall_s": 9.0, "first_sample_at": 102.0}))
    assert "time_to_first_sample_s" not in finish_summary(tmp_path, 12.0)


def test_a_launched_roles_session_waits_for_the_router(free_port: Callable[[], int]) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    settings = BusSettings(mode="client", connect=[endpoint], connect_timeout_s=0.3)
    stop = threading.Event()
    opened: list[Bus] = []
    failed: list[BaseException] = []

    def role() -> None:
        try:
            opened.append(open_bus(settings, os.getpid(), stop))
        except BaseException as error:
            failed.append(error)

    thread = threading.Thread(target=role, daemon=True)
    thread.start()
    router = None
    try:
        with pytest.raises(zenoh.ZError):  # no router yet: a single try fails
            ZenohBus(settings)
        router = ZenohBus(BusSettings(mode="router", listen=[endpoint]))
        thread.join(DEADLINE_S)
        assert not failed, failed
        assert len(opened) == 1
    finally:
        stop.set()
        thread.join(DEADLINE_S)
        for bus in opened:
            bus.close()
        if router is not None:
            router.close()


def test_a_launched_role_gives_up_once_stopped(free_port: Callable[[], int]) -> None:
    settings = BusSettings(mode="client", connect=[f"tcp/127.0.0.1:{free_port()}"], connect_timeout_s=0.3)
    stop = threading.Event()
    stop.set()
    with pytest.raises(zenoh.ZError):
        open_bus(settings, os.getpid(), stop)
