"""Exported policies (ONNX, TorchScript) return the torch policy's deterministic actions; the sidecar
documents the history layout."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
import torch
from typer.testing import CliRunner

from pogrl.actor.core import task_layout
from pogrl.cli.main import app
from pogrl.learner.export import ExportError, ExportInfo, export_policy
from pogrl.policy.files import POLICY_FILE, save_policy
from pogrl.policy.history import HistoryLayout
from pogrl.policy.networks import PolicyNet
from pogrl.policy.saved import load_policy
from pogrl.proto import PolicySpec
from pogrl.services.config.settings import build_config, dump_config
from pogrl.services.runtime.launcher import CONFIG_FILE

LAYOUTS = {
    "categorical": HistoryLayout(obs_dim=4, action_dim=3, discrete=True, length=4),
    "gaussian": HistoryLayout(obs_dim=5, action_dim=2, discrete=False, length=3),
    "squashed_gaussian": HistoryLayout(obs_dim=5, action_dim=2, discrete=False, length=3),
}


def random_policy(kind: str, layout: HistoryLayout, seed: int = 0, obs_norm: bool = False) -> PolicyNet:
    torch.manual_seed(seed)
    spec = PolicySpec(kind=kind, input_dim=layout.input_dim, action_dim=layout.action_dim, hidden=[16, 16],  # type: ignore[arg-type]
                      activation="tanh", obs_norm=obs_norm)
    net = PolicyNet(spec)
    with torch.no_grad():  # a policy far from its near-zero initial output, so argmax and means differ by row
        for param in net.parameters():
            param.add_(torch.randn_like(param) * 0.5)
        if kind == "squashed_gaussian":
            net.action_scale.copy_(torch.tensor([2.0, 0.5]))
            net.action_bias.copy_(torch.tensor([0.1, -0.2]))
        if obs_norm:
            net.obs_mean.copy_(torch.randn(layout.input_dim))
            net.obs_std.copy_(torch.rand(layout.input_dim) + 0.5)
    return net.eval()


def torch_actions(net: PolicyNet, histories: np.ndarray) -> np.ndarray:
    """The reference: argmax of the categorical, mean of the Gaussian, tanh of the squashed mean, from the
    distributions the learner trains."""
    x = torch.from_numpy(histories)
    with torch.no_grad():
        if net.spec.kind == "squashed_gaussian":
            mean, _ = net.mean_log_std(x)
            return (torch.tanh(mean) * net.action_scale + net.action_bias).numpy()
        dist = net.distribution(x)
        if net.spec.kind == "categorical":
            return dist.probs.argmax(-1).numpy()  # type: ignore[attr-defined]
        return dist.mean.numpy()


def random_histories(layout: HistoryLayout, n: int = 256, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.normal(0.0, 2.0, (n, layout.input_dim)).astype(np.float32)


def saved(tmp_path: Path, kind: str, obs_norm: bool = False) -> tuple[PolicyNet, Path]:
    layout = LAYOUTS[kind]
    net = random_policy(kind, layout, obs_norm=obs_norm)
    path = tmp_path / POLICY_FILE
    save_policy(path, net, layout, version=7)
    return net, path


def run_exported(fmt: str, model: Path, histories: np.ndarray) -> np.ndarray:
    if fmt == "torchscript":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)  # torch 2.13 deprecates TorchScript in favour of export
            loaded = torch.jit.load(str(model))
        with torch.no_grad():
            return np.asarray(loaded(torch.from_numpy(histories)).numpy())
    import onnxruntime

    session = onnxruntime.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    return np.asarray(session.run(["action"], {"history": histories})[0])


@pytest.mark.parametrize("fmt", ["torchscript", "onnx"])
@pytest.mark.parametrize(("kind", "obs_norm"), [("categorical", False), ("gaussian", False),
                                                ("gaussian", True), ("squashed_gaussian", False)])
def test_exported_actions_equal_the_torch_policy(fmt: str, kind: str, obs_norm: bool, tmp_path: Path) -> None:
    if fmt == "onnx":
        pytest.importorskip("onnxruntime", reason="the ONNX check runs the model with onnxruntime (pogrl[export])")
    net, path = saved(tmp_path, kind, obs_norm)
    out = tmp_path / ("policy.onnx" if fmt == "onnx" else "policy.ts.pt")
    export_policy(load_policy(path), fmt, out)  # type: ignore[arg-type]
    histories = random_histories(LAYOUTS[kind])
    expected = torch_actions(net, histories)
    got = run_exported(fmt, out, histories)
    assert got.shape == expected.shape
    if kind == "categorical":
        assert got.dtype == np.int64
        assert len(np.unique(expected)) == 3  # the random histories exercise every action
        np.testing.assert_array_equal(got, expected)
    else:
        np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-5)
    one = run_exported(fmt, out, histories[:1])  # any batch size, not only the example's
    np.testing.assert_allclose(one, expected[:1], rtol=1e-5, atol=1e-5)


def test_sidecar_documents_the_history_layout(tmp_path: Path) -> None:
    _, path = saved(tmp_path, "gaussian")
    info = ExportInfo(task="t", run_id="r", observation_names=tuple(f"o{i}" for i in range(5)),
                      action_low=(-1.0, -2.0), action_high=(1.0, 2.0))
    written = export_policy(load_policy(path), "torchscript", tmp_path / "p.pt", info)
    doc = json.loads(written.sidecar.read_text())
    layout = LAYOUTS["gaussian"]
    history = doc["history"]
    assert (history["length"], history["frame_dim"], history["input_dim"]) == (3, 8, 24)
    assert history["flag_value"] == 1.0
    fields = history["frame_fields"]
    assert [f["name"] for f in fields] == ["flag", "observation", "previous_action"]
    assert [f["offset"] for f in fields] == [0, 1, 1 + layout.obs_dim]
    assert sum(f["size"] for f in fields) == layout.frame_dim
    assert fields[1]["names"] == ["o0", "o1", "o2", "o3", "o4"]
    assert doc["input"] == {"name": "history", "dtype": "float32", "shape": ["batch", 24]}
    assert doc["output"]["low"] == [-1.0, -2.0]
    assert doc["output"]["high"] == [1.0, 2.0]
    assert doc["policy_version"] == 7
    assert doc["file"] == "p.pt"


def test_a_frame_built_as_the_sidecar_says_matches_the_actor_history(tmp_path: Path) -> None:
    """A client that follows the sidecar builds the same input the actor's HistoryWindow builds."""
    from pogrl.policy.history import HistoryWindow

    layout = LAYOUTS["categorical"]
    doc_path = export_policy(load_policy(saved(tmp_path, "categorical")[1]), "torchscript", tmp_path / "p.pt").sidecar
    doc = json.loads(doc_path.read_text())["history"]
    rng = np.random.default_rng(0)
    window = HistoryWindow(layout, 1)
    frames: list[np.ndarray] = []
    prev = np.zeros(layout.action_dim, np.float32)
    for t in range(6):
        obs = rng.normal(size=layout.obs_dim).astype(np.float32)
        window.push(obs[None], np.ones(1, np.float32), prev[None], np.array([t == 0]))
        frame = np.zeros(doc["frame_dim"], np.float32)
        fields = {f["name"]: f for f in doc["frame_fields"]}
        frame[fields["flag"]["offset"]] = doc["flag_value"]
        frame[fields["observation"]["offset"]:][:layout.obs_dim] = obs
        frame[fields["previous_action"]["offset"]:][:layout.action_dim] = prev
        frames.insert(0, frame)
        padded = (frames + [np.zeros(doc["frame_dim"], np.float32)] * doc["length"])[: doc["length"]]
        np.testing.assert_array_equal(np.concatenate(padded), window.inputs()[0])
        prev = np.eye(layout.action_dim, dtype=np.float32)[rng.integers(layout.action_dim)]


def test_recurrent_policies_are_refused_with_a_reason(tmp_path: Path) -> None:
    from pogrl.policy.recurrent_networks import RecurrentPolicyNet

    layout = HistoryLayout(obs_dim=4, action_dim=2, discrete=True, length=1)
    spec = PolicySpec(kind="categorical", input_dim=layout.input_dim, action_dim=2, hidden=[], activation="tanh",
                      lstm_hidden=8)
    save_policy(tmp_path / POLICY_FILE, RecurrentPolicyNet(spec), layout, 1)
    with pytest.raises(ExportError, match="recurrent"):
        export_policy(load_policy(tmp_path), "torchscript", tmp_path / "p.pt")


def test_onnx_without_its_packages_fails_with_the_install_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import pogrl.learner.export as export_module

    real = export_module.importlib.util.find_spec
    monkeypatch.setattr(export_module.importlib.util, "find_spec",
                        lambda name, *a: None if name == "onnxscript" else real(name, *a))
    _, path = saved(tmp_path, "categorical")
    with pytest.raises(ExportError, match=r"onnxscript: pip install 'pogrl\[export\]'"):
        export_policy(load_policy(path), "onnx", tmp_path / "p.onnx")


def test_cli_exports_a_run_directory(tmp_path: Path) -> None:
    config = build_config({"task": "gym:Pendulum-v1", "algo": "copos", "history_length": 2})
    dump_config(config, tmp_path / CONFIG_FILE)
    layout = task_layout(config.make_task(), 2)
    net = random_policy("gaussian", layout)
    save_policy(tmp_path / POLICY_FILE, net, layout, 3)
    result = CliRunner().invoke(app, ["export", "--run-dir", str(tmp_path), "--format", "torchscript"])
    assert result.exit_code == 0, result.output
    paths = json.loads(result.output.strip().splitlines()[-1])
    doc = json.loads(Path(paths["sidecar"]).read_text())
    assert doc["task"] == "gym:Pendulum-v1"
    assert doc["output"]["low"] == [-2.0]
    assert doc["output"]["high"] == [2.0]
    histories = random_histories(layout, 32)
    np.testing.assert_allclose(run_exported("torchscript", Path(paths["model"]), histories),
                               torch_actions(net, histories), rtol=1e-5, atol=1e-5)
    bad = CliRunner().invoke(app, ["export", "--run-dir", str(tmp_path), "--format", "tflite"])
    assert bad.exit_code == 2
    words = " ".join(line.strip("│ ") for line in bad.output.splitlines())
    assert "'tflite' is not one of 'onnx', 'torchscript'" in words  # the choices, named
