"""The numpy value fit takes exactly the steps torch's autograd and Adam take."""

from __future__ import annotations

import copy
from typing import Any

import pytest
import torch
from torch import nn

from pogrl.learner.copos import COPOS, COPOSConfig
from pogrl.learner.trpo import TRPO, TRPOConfig
from pogrl.learner.trust_region import fit_value
from pogrl.learner.trust_region import value as value_module
from pogrl.learner.trust_region.numpy_regression import adam_settings, mlp_layers
from pogrl.policy.history import HistoryLayout
from pogrl.policy.networks import ValueNet
from tests.learner.copos.helpers import own_batch


def _problem(activation: str, seed: int = 0) -> tuple[ValueNet, torch.Tensor, torch.Tensor]:
    torch.manual_seed(seed)
    value = ValueNet(7, (16, 8), activation)
    gen = torch.Generator().manual_seed(seed)
    inputs = torch.randn(300, 7, generator=gen)
    targets = torch.sin(inputs[:, 0]) + inputs[:, 1] * inputs[:, 2]
    return value, inputs, targets


def _fit(value: nn.Module, optimizer: torch.optim.Optimizer, inputs: torch.Tensor, targets: torch.Tensor,
         seed: int, use_numpy: bool) -> float:
    gen = torch.Generator().manual_seed(seed)
    return fit_value(value, optimizer, inputs, targets, epochs=3, minibatch=64, generator=gen, use_numpy=use_numpy)


def _assert_same(a: nn.Module, b: nn.Module, opt_a: torch.optim.Optimizer, opt_b: torch.optim.Optimizer) -> None:
    for (name, pa), pb in zip(a.named_parameters(), b.parameters(), strict=True):
        torch.testing.assert_close(pa, pb, rtol=1e-4, atol=1e-5, msg=name)
        for key in ("exp_avg", "exp_avg_sq", "step"):
            torch.testing.assert_close(opt_a.state[pa][key], opt_b.state[pb][key], rtol=1e-4, atol=1e-6, msg=key)


@pytest.mark.parametrize("activation", ["tanh", "relu"])
def test_numpy_fit_matches_torch_over_consecutive_fits(activation: str) -> None:
    torch_net, inputs, targets = _problem(activation)
    numpy_net = copy.deepcopy(torch_net)
    torch_opt = torch.optim.Adam(torch_net.parameters(), lr=1e-3)
    numpy_opt = torch.optim.Adam(numpy_net.parameters(), lr=1e-3)
    for call in range(3):  # the second and third calls continue the Adam moments and step count
        torch_loss = _fit(torch_net, torch_opt, inputs, targets, call, use_numpy=False)
        numpy_loss = _fit(numpy_net, numpy_opt, inputs, targets, call, use_numpy=True)
        assert numpy_loss == pytest.approx(torch_loss, rel=1e-4)
        _assert_same(torch_net, numpy_net, torch_opt, numpy_opt)
    assert float(numpy_opt.state[next(numpy_net.parameters())]["step"]) == 3 * 3 * (300 // 64)


def test_numpy_fit_continues_a_torch_fit_and_survives_a_state_dict_round_trip() -> None:
    reference, inputs, targets = _problem("tanh", seed=1)
    mixed = copy.deepcopy(reference)
    ref_opt = torch.optim.Adam(reference.parameters(), lr=3e-3)
    mixed_opt = torch.optim.Adam(mixed.parameters(), lr=3e-3)
    _fit(reference, ref_opt, inputs, targets, 0, use_numpy=False)
    _fit(mixed, mixed_opt, inputs, targets, 0, use_numpy=False)
    _fit(mixed, mixed_opt, inputs, targets, 1, use_numpy=True)  # numpy after torch
    restored = copy.deepcopy(mixed)
    restored_opt = torch.optim.Adam(restored.parameters(), lr=3e-3)
    restored_opt.load_state_dict(mixed_opt.state_dict())
    _fit(restored, restored_opt, inputs, targets, 2, use_numpy=False)  # torch after numpy, from a checkpoint
    _fit(reference, ref_opt, inputs, targets, 1, use_numpy=False)
    _fit(reference, ref_opt, inputs, targets, 2, use_numpy=False)
    _assert_same(reference, restored, ref_opt, restored_opt)


def test_numpy_fit_reduces_the_error_like_the_torch_fit() -> None:
    value, inputs, targets = _problem("tanh", seed=2)
    before = (value(inputs) - targets).pow(2).mean().item()
    optimizer = torch.optim.Adam(value.parameters(), lr=1e-2)
    for call in range(10):
        _fit(value, optimizer, inputs, targets, call, use_numpy=True)
    assert (value(inputs) - targets).pow(2).mean().item() < 0.3 * before


def test_other_modules_and_optimizers_take_the_torch_path() -> None:
    assert mlp_layers(nn.Sequential(nn.Linear(3, 4), nn.LayerNorm(4), nn.Linear(4, 1))) is None
    assert mlp_layers(nn.Sequential(nn.Linear(3, 4), nn.Tanh(), nn.Linear(4, 2))) is None  # two outputs
    assert mlp_layers(nn.Sequential(nn.Linear(3, 4), nn.Tanh())) is None  # ends in an activation
    assert mlp_layers(ValueNet(3, (4,), "tanh")) is not None
    params = list(ValueNet(3, (4,), "tanh").parameters())
    assert adam_settings(torch.optim.Adam(params, weight_decay=1e-4)) is None
    assert adam_settings(torch.optim.AdamW(params)) is None
    assert adam_settings(torch.optim.Adam(params, lr=2e-3, eps=1e-6)) == (2e-3, 0.9, 0.999, 1e-6)


def test_a_module_the_numpy_path_does_not_know_still_fits() -> None:
    torch.manual_seed(0)
    value = nn.Sequential(nn.Linear(3, 8), nn.LayerNorm(8), nn.Tanh(), nn.Linear(8, 1), nn.Flatten(0))
    gen = torch.Generator().manual_seed(0)
    inputs = torch.randn(128, 3, generator=gen)
    targets = inputs.sum(1)
    optimizer = torch.optim.Adam(value.parameters(), lr=1e-2)
    before = (value(inputs) - targets).pow(2).mean().item()
    fit_value(value, optimizer, inputs, targets, epochs=20, minibatch=32, generator=gen)
    assert (value(inputs) - targets).pow(2).mean().item() < 0.5 * before


@pytest.mark.parametrize("algo", ["copos", "trpo"])
def test_the_config_field_value_fit_picks_the_fit(algo: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """value_fit is a config field of COPOS and TRPO; both settings take the same update."""
    layout = HistoryLayout(obs_dim=3, action_dim=2, discrete=False, length=2)
    numpy_calls: list[int] = []
    real = value_module.fit_mlp_numpy

    def counted(*args: Any, **kwargs: Any) -> float:
        numpy_calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(value_module, "fit_mlp_numpy", counted)
    agents = []
    for fit in ("torch", "numpy"):
        torch.manual_seed(0)
        agents.append(COPOS(layout, COPOSConfig(batch_steps=200, total_steps=2000, value_fit=fit)) if algo == "copos"
                      else TRPO(layout, TRPOConfig(batch_steps=200, value_fit=fit)))
    inputs = torch.randn(200, layout.input_dim, generator=torch.Generator().manual_seed(3))
    batch = own_batch(agents[0].policy, inputs, seed=4)
    infos = []
    for agent in agents:
        before = len(numpy_calls)
        infos.append(agent.update(batch, torch.Generator().manual_seed(5)))
        assert len(numpy_calls) - before == (1 if agent.settings.value_fit == "numpy" else 0)
    assert infos[0]["loss/value"] == pytest.approx(infos[1]["loss/value"], rel=1e-4)
    _assert_same(agents[0].value, agents[1].value, agents[0].value_optimizer, agents[1].value_optimizer)
    with pytest.raises(ValueError, match="value_fit"):
        COPOSConfig(value_fit="jax")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="value_fit"):
        TRPOConfig(value_fit="jax")  # type: ignore[arg-type]
