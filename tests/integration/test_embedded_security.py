"""`pogrl train`'s embedded default closes the bus: its router on loopback admits only the run's own users
(per-run credentials in RUN_DIR/secrets, owner-only), holds each to its role, and `pogrl status` / `pogrl
control` find the API's address and token in the run directory."""

from __future__ import annotations

import json
import stat
import subprocess
from pathlib import Path

import pytest
import zenoh
from typer.testing import CliRunner

from pogrl.cli.main import app
from pogrl.core import Inbox
from pogrl.proto import PROTOCOL_MAJOR, Command, Keys, encode
from pogrl.services.bus.credentials import API_TOKEN_FILE, USERS_FILE
from pogrl.services.bus.zenoh_bus import ZenohBus
from pogrl.services.config.settings import BusSettings, load_config
from pogrl.services.runtime.launcher import ENDPOINT_FILE, free_port
from tests.integration.processes import interrupt, pogrl_command, wait_for

DEADLINE_S = 30.0


def _marked(publisher: ZenohBus, key: str, inbox: Inbox, mark: bytes, resend: bool) -> bool:
    if resend:
        publisher.publish(key, mark, reliable=True)
    return any(s.payload == mark for s in inbox.drain())


def _status(run_dir: Path) -> dict[str, object] | None:
    result = CliRunner().invoke(app, ["status", "--run-dir", str(run_dir), "--json"])
    return json.loads(result.output) if result.exit_code == 0 else None


def test_a_local_run_admits_its_own_roles_only(tmp_path: Path) -> None:
    run_dir = tmp_path / "run"
    launcher = subprocess.Popen(pogrl_command("train", "--task", "cartpole", "--steps", "500000", "--actors", "1",
                                              "--no-progress", "--api-port", str(free_port()), "--run-dir",
                                              str(run_dir)), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    opened: list[ZenohBus] = []
    try:
        wait_for(lambda: ((_status(run_dir) or {}).get("global_samples") or 0) > 0, 120, "the run training", launcher)
        secrets = run_dir / "secrets"
        assert stat.S_IMODE(secrets.stat().st_mode) == 0o700
        assert {stat.S_IMODE(p.stat().st_mode) for p in secrets.iterdir()} == {0o600}
        config = load_config(run_dir / "config.yaml")
        endpoint = (run_dir / ENDPOINT_FILE).read_text().strip()
        keys = Keys(config.run_id)

        # another local user cannot read the secrets: without credentials there is no session at all
        with pytest.raises(zenoh.ZError):
            ZenohBus(BusSettings(mode="client", connect=[endpoint], connect_timeout_s=1.0))

        def session(user: str) -> ZenohBus:
            opened.append(ZenohBus(BusSettings(mode="client", connect=[endpoint],
                                               security=config.bus.security.as_user(user))))
            return opened[-1]

        # actor-0's own credential cannot pause the run: the API (which reads commands and every Stats) sees
        # actor-0's Stats-key message sent after the forged command, and no command before it
        observer, forger = session("api"), session("actor-0")
        commands = observer.subscribe(keys.command).inbox
        marks = observer.subscribe(keys.stats("actor", "actor-0")).inbox
        mark = keys.stats("actor", "actor-0")
        wait_for(lambda: _marked(forger, mark, marks, b"ready", True), DEADLINE_S, "actor-0's session")
        pause = Command(v=PROTOCOL_MAJOR, run_id=config.run_id, command="pause", issued_by="forger")
        forger.publish(keys.command, encode(pause), reliable=True)
        forger.publish(mark, b"after", reliable=True)  # after the forged command, on the same link
        wait_for(lambda: _marked(forger, mark, marks, b"after", False), DEADLINE_S, "the mark after the forgery")
        assert commands.drain() == []
        assert (_status(run_dir) or {}).get("paused") is False

        # the operator's way in: the API with the token the run wrote for it
        assert (secrets / API_TOKEN_FILE).exists()
        assert USERS_FILE in {p.name for p in secrets.iterdir()}
        stop = CliRunner().invoke(app, ["control", "stop", "--run-dir", str(run_dir)])
        assert stop.exit_code == 0, stop.output
        assert launcher.wait(timeout=120) == 0, launcher.stderr.read().decode()[-3000:]  # type: ignore[union-attr]
        assert json.loads((run_dir / "summary.json").read_text()).get("stopped") is True
    finally:
        for bus in opened:
            bus.close()
        interrupt(launcher)
