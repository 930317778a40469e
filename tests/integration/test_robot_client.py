"""The protocol-only robot client (examples/robot_client: zenoh, msgpack, numpy, nothing of pogrl)
trains a live run: real router, scheduler and learner processes over Zenoh on loopback, no pogrl actor."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import yaml

from pogrl.services.bus.zenoh_bus import connect_when_ready
from pogrl.services.config.settings import BusSettings
from pogrl.services.runtime.launcher import free_port
from tests.integration.processes import pogrl_command, stop_all, wait_for

CLIENT = Path(__file__).resolve().parents[2] / "examples" / "robot_client"
STDLIB = set(sys.stdlib_module_names)
ALLOWED = {"zenoh", "msgpack", "numpy", "plant", "policy", "wire"}
# The client runs under a wrapper that fails if anything of pogrl got imported.
WRAPPER = """
import runpy, sys
sys.argv = ["robot_client.py", *sys.argv[1:]]
sys.path.insert(0, ".")
try:
    runpy.run_path("robot_client.py", run_name="__main__")
    code = 0
except SystemExit as exit_:
    code = exit_.code or 0
leaked = sorted(m for m in sys.modules if m.split(".")[0] == "pogrl")
print("pogrl modules:", leaked, file=sys.stderr)
sys.exit(code or (3 if leaked else 0))
"""


def imported_modules(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_the_client_imports_only_zenoh_msgpack_numpy_and_the_standard_library() -> None:
    for path in CLIENT.glob("*.py"):
        outside = imported_modules(path) - STDLIB - ALLOWED
        assert not outside, f"{path.name} imports {outside}"


def test_the_protocol_only_client_trains_a_live_run(tmp_path: Path) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    steps = 3072
    config_path = tmp_path / "run.yaml"
    config_path.write_text(yaml.safe_dump({
        "run_id": "robot-client", "task": "cartpole", "mask": "1,3", "algo": "ppo", "obs": "guided",
        "steps": steps, "actors": 0, "ppo": {"batch_steps": 512, "minibatches": 4, "epochs": 2}}))
    run_dir = tmp_path / "run"
    common = ["--config", str(config_path), "--connect", endpoint]
    procs = [subprocess.Popen(pogrl_command("router", "--listen", endpoint), stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    bus = connect_when_ready(BusSettings(mode="client", connect=[endpoint]), lambda: procs[0].poll() is None)
    bus.close()
    client: subprocess.Popen[bytes] | None = None
    try:
        for args in (["scheduler"], ["learner", "--run-dir", str(run_dir)]):
            procs.append(subprocess.Popen(pogrl_command(*args, *common), stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL))
        client = subprocess.Popen([sys.executable, "-c", WRAPPER, "--connect", endpoint, "--run-id", "robot-client",
                                   "--mask", "1,3", "--seed", "3"], cwd=CLIENT, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE)
        summary_path = run_dir / "summary.json"
        wait_for(summary_path.exists, 240, "the run to finish on the client's samples", client)
        out, err = client.communicate(timeout=60)  # it leaves by itself when the run is done
        assert client.returncode == 0, err.decode()[-2000:]
        assert "pogrl modules: []" in err.decode()
        report = json.loads(out.decode().strip().splitlines()[-1])
        summary = json.loads(summary_path.read_text())
        print("client:", report, "\nlearner:", {k: summary[k] for k in ("global_samples", "iterations", "dropped",
                                                                         "return_last40", "episodes")})
        assert summary["global_samples"] >= steps
        assert summary["iterations"] == summary["policy_version"] >= steps // 512
        assert report["versions"] >= summary["iterations"]  # it took every new version of the weights
        assert report["steps"] >= steps
        assert report["skipped_messages"] == 0
        assert set(summary["dropped"]) <= {"stale", "policy_lag", "not_accepting"}  # none malformed or misshapen
        records = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
        assert records[-1]["mix/p_partial"] == 1.0  # guided: the client acted on partial views by the end
        # The learner recomputes each action's log-probability from the history it rebuilds out of the
        # chunks; a client whose log-probabilities or inputs were off would show ratios far from 1 (clipped).
        assert max(r["policy/clip_fraction"] for r in records) < 0.05
        assert max(r["policy/kl"] for r in records) < 0.02
    finally:
        stop_all([*([client] if client else []), *procs])


def test_the_clients_history_network_and_chunks_match_pogrl(tmp_path: Path) -> None:
    """Offline: the client's input and network output equal pogrl's for the same weights and episode,
    and its chunks pass the learner's decoder."""
    import msgpack
    import numpy as np
    import torch

    from pogrl.policy.history import HistoryLayout, HistoryWindow
    from pogrl.policy.networks import PolicyNet, tensors_from_module
    from pogrl.proto import PROTOCOL_MAJOR, Decoder, PolicySpec, PolicyWeights, TrajectoryChunk, encode

    shadowed = {name: sys.modules.pop(name) for name in list(sys.modules)  # tests/policy is "policy" to pytest
                if name == "policy" or name.startswith("policy.")}
    sys.path.insert(0, str(CLIENT))
    try:
        import robot_client  # type: ignore[import-not-found]
        from policy import History, Policy  # type: ignore[import-not-found]
    finally:
        sys.path.remove(str(CLIENT))
        sys.modules.pop("policy", None)
        sys.modules.update(shadowed)
    layout = HistoryLayout(obs_dim=4, action_dim=2, discrete=True, length=4)
    torch.manual_seed(0)
    spec = PolicySpec(kind="categorical", input_dim=layout.input_dim, action_dim=2, hidden=[8, 8],
                      activation="tanh", obs_norm=True)
    net = PolicyNet(spec)
    with torch.no_grad():
        for param in net.parameters():
            param.add_(torch.randn_like(param))
        net.obs_mean.copy_(torch.randn(layout.input_dim) * 0.1)
        net.obs_std.copy_(torch.rand(layout.input_dim) + 0.5)
    weights = PolicyWeights(v=PROTOCOL_MAJOR, run_id="r", version=3, iteration=3, spec=spec,
                            tensors=tensors_from_module(net))
    policy = Policy(msgpack.unpackb(encode(weights), raw=False), obs_dim=4)
    assert policy.length == 4
    history, window = History(4, 4, 2, True), HistoryWindow(layout, 1)
    rng = np.random.default_rng(0)
    episode = None
    previous = None
    for t in range(7):
        full = rng.normal(size=4).astype(np.float32)
        partial = full.copy()
        partial[[1, 3]] = 0.0
        acted = bool(rng.random() < 0.5)
        view = partial if acted else full
        history.push(view, acted, previous, start=t == 0)
        prev = np.zeros((1, 2), np.float32) if previous is None else np.eye(2, dtype=np.float32)[[int(previous)]]
        window.push(view[None], np.array([acted]), prev, np.array([t == 0]))
        np.testing.assert_array_equal(history.input(), window.inputs()[0])
        with torch.no_grad():
            expected = net.body(net.normalize(torch.from_numpy(window.inputs()))).numpy()[0]
        np.testing.assert_allclose(policy.output(history.input()), expected, rtol=1e-5, atol=1e-5)
        if episode is None:
            episode = robot_client.Episode(0, full, partial, acted)
        else:
            episode.add((previous, -0.7, 1.0, False, False), full, partial, acted)
        previous, _ = policy.act(history.input(), rng)
    assert episode is not None
    first = Decoder(TrajectoryChunk).decode(episode.chunk("r", "robot", 0, 3, 4), "r")
    episode.add((previous, -0.7, 1.0, True, False), full, partial, acted)
    second = Decoder(TrajectoryChunk).decode(episode.chunk("r", "robot", 1, 3, 4), "r")
    assert (first.first_step, first.n_context, first.rewards.shape) == (0, 0, [6])
    assert (second.first_step, second.n_context, second.rewards.shape) == (6, 4, [5])
    assert second.terminated.to_numpy().tolist() == [False] * 4 + [True]
