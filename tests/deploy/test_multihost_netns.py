"""Two hosts as network namespaces joined by a veth pair (10.123.0.1 <-> 10.123.0.2, inside namespaces this
test creates): `pogrl cluster up` runs router, scheduler and learner on host A, another runs the actor on host B
and dials tls/10.123.0.1:7447 with the credentials of `pogrl secrets init` (docs/deploy.md, "Several machines");
the run finishes, so every chunk and weight crossed the veth link, through TLS and the per-role access control."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.integration.processes import wait_for

A, B = f"pogrl-a-{os.getpid()}", f"pogrl-b-{os.getpid()}"
VETH_A, VETH_B = f"pga{os.getpid() % 100000}", f"pgb{os.getpid() % 100000}"
ROUTER = "tls/10.123.0.1:7447"
STEPS = 1024


def _ip(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=False)


def _why_not() -> str | None:
    if shutil.which("ip") is None:
        return "the `ip` command (iproute2) is not installed"
    probe = _ip("netns", "add", A)
    if probe.returncode != 0:
        return f"`ip netns add` is not permitted here: {probe.stderr.strip()}"
    return None


@pytest.fixture
def hosts() -> Iterator[None]:
    reason = _why_not()
    if reason:
        pytest.skip(reason)
    try:
        for step in (["netns", "add", B],
                     ["link", "add", VETH_A, "type", "veth", "peer", "name", VETH_B],
                     ["link", "set", VETH_A, "netns", A], ["link", "set", VETH_B, "netns", B],
                     ["-n", A, "addr", "add", "10.123.0.1/24", "dev", VETH_A],
                     ["-n", B, "addr", "add", "10.123.0.2/24", "dev", VETH_B],
                     ["-n", A, "link", "set", VETH_A, "up"], ["-n", B, "link", "set", VETH_B, "up"],
                     ["-n", A, "link", "set", "lo", "up"], ["-n", B, "link", "set", "lo", "up"]):
            result = _ip(*step)
            assert result.returncode == 0, f"ip {' '.join(step)}: {result.stderr}"
        yield
    finally:
        _ip("netns", "del", A)  # deleting a namespace removes its end of the veth pair, and so the pair
        _ip("netns", "del", B)


def _bytes(namespace: str, device: str) -> int:
    stats = json.loads(_ip("-n", namespace, "-s", "-j", "link", "show", device).stdout)[0]["stats64"]
    return int(stats["rx"]["bytes"]) + int(stats["tx"]["bytes"])


def _cluster_up(namespace: str, *args: str, log: Path) -> subprocess.Popen[bytes]:
    """`pogrl cluster up` in `namespace`; its own session (watching the run) as the control user, each service
    it starts as its own role's user."""
    command = ["ip", "netns", "exec", namespace, sys.executable, "-m", "pogrl.cli.cluster", "up", *args]
    return subprocess.Popen(command, stdout=log.open("wb"), stderr=subprocess.STDOUT, start_new_session=True,
                            env=dict(os.environ, POGRL_BUS_USER="control"))


def _stop(process: subprocess.Popen[bytes]) -> None:
    if process.poll() is None:
        process.send_signal(signal.SIGTERM)
        try:
            process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=10)


@pytest.mark.slow  # about 55 s on 2 cores: six processes import torch; run with -m slow
def test_actors_on_another_host_train_through_the_router(hosts: None, tmp_path: Path) -> None:
    if shutil.which("openssl") is None:
        pytest.skip("openssl is not installed: cannot make certificates")
    from pogrl.services.bus.credentials import SECURITY_FILE, init_deployment

    init_deployment(tmp_path / "secrets", "netns", actors=1, hosts=["10.123.0.1"])
    config = tmp_path / "run.yaml"
    config.write_text(f"run_id: netns\ntask: cartpole\nsteps: {STEPS}\n"
                      "ppo: {batch_steps: 512, epochs: 1, minibatches: 4}\n"
                      + (tmp_path / "secrets" / SECURITY_FILE).read_text())
    run_dir = tmp_path / "run"
    before = _bytes(B, VETH_B)
    host_a = _cluster_up(A, "--config", str(config), "--services", "router,scheduler,learner", "--listen",
                         "tls/0.0.0.0:7447", "--connect", "tls/127.0.0.1:7447", "--run-dir", str(run_dir),
                         "--exit-when-done", log=tmp_path / "host-a.log")
    host_b = None
    try:
        host_b = _cluster_up(B, "--config", str(config), "--services", "actor", "--actors", "1", "--connect", ROUTER,
                             "--run-dir", str(tmp_path / "b"), log=tmp_path / "host-b.log")
        summary = run_dir / "summary.json"
        wait_for(lambda: host_a.poll() is not None, 180, "host A's run to finish")
        assert host_a.returncode == 0, (tmp_path / "host-a.log").read_text()[-3000:]
        assert json.loads(summary.read_text())["global_samples"] >= STEPS
        wait_for(lambda: host_b.poll() is not None, 60, "host B's actor to stop on the run's stop command")
        assert host_b.returncode == 0, (tmp_path / "host-b.log").read_text()[-3000:]
        crossed = _bytes(B, VETH_B) - before
        print(f"observed: {crossed} bytes crossed the veth link; summary {summary.read_text()[:200]}")
        assert crossed > 10_000
    finally:
        _stop(host_a)
        if host_b is not None:
            _stop(host_b)
