"""Minibatch Adam regression of a small MLP in numpy, in place on a torch module and its torch Adam.

The value fit of COPOS and TRPO is hundreds of Adam steps on 64-row minibatches of a 2x32 network:
torch's per-operation overhead dominates there, and numpy does the same arithmetic (float32, torch
Adam's update rule) several times faster. The module's parameters and the optimizer's `exp_avg`,
`exp_avg_sq` and `step` entries are updated through shared memory, so checkpoints, `state_dict`
and the torch code path see exactly what a torch fit would have left.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

_ACTIVATIONS = {nn.Tanh: "tanh", nn.ReLU: "relu"}


@dataclass(frozen=True)
class _Layer:
    weight: torch.Tensor  # [out, in], a parameter
    bias: torch.Tensor  # [out], a parameter
    activation: str | None  # None on the output layer


def mlp_layers(module: nn.Module) -> list[_Layer] | None:
    """The Linear/activation layers of a plain MLP with one output (a Sequential, possibly as the
    module's `body`); None for anything else, which then takes the torch path."""
    body = getattr(module, "body", module)
    if not isinstance(body, nn.Sequential):
        return None
    layers: list[_Layer] = []
    children = list(body.children())
    i = 0
    while i < len(children):
        linear = children[i]
        if not isinstance(linear, nn.Linear) or linear.bias is None:
            return None
        activation = _ACTIVATIONS.get(type(children[i + 1])) if i + 1 < len(children) else None
        if i + 1 < len(children) and activation is None:
            return None
        layers.append(_Layer(linear.weight, linear.bias, activation))
        i += 2 if activation else 1
    if not layers or layers[-1].activation is not None or layers[-1].weight.shape[0] != 1:
        return None
    if set(dict(module.named_parameters()).values()) != {p for layer in layers for p in (layer.weight, layer.bias)}:
        return None
    return layers


def adam_settings(optimizer: torch.optim.Optimizer) -> tuple[float, float, float, float] | None:
    """(lr, beta1, beta2, eps) of a plain torch Adam (one group, no weight decay, amsgrad or
    maximize); None otherwise."""
    if type(optimizer) is not torch.optim.Adam or len(optimizer.param_groups) != 1:
        return None
    group = optimizer.param_groups[0]
    if group["weight_decay"] or group["amsgrad"] or group["maximize"] or isinstance(group["lr"], torch.Tensor):
        return None
    beta1, beta2 = group["betas"]
    return float(group["lr"]), float(beta1), float(beta2), float(group["eps"])


def _adam_state(optimizer: torch.optim.Optimizer, param: torch.Tensor) -> dict[str, torch.Tensor]:
    state = optimizer.state[param]
    if not state:  # as torch's Adam initialises on its first step
        state["step"] = torch.tensor(0.0)
        state["exp_avg"] = torch.zeros_like(param, memory_format=torch.preserve_format)
        state["exp_avg_sq"] = torch.zeros_like(param, memory_format=torch.preserve_format)
    return state


def fit_mlp_numpy(
    layers: list[_Layer],
    optimizer: torch.optim.Optimizer,
    settings: tuple[float, float, float, float],
    inputs: np.ndarray,
    targets: np.ndarray,
    orders: list[np.ndarray],
    minibatch: int,
) -> float:
    """One pass per entry of `orders` (a permutation of the rows) of MSE minibatch steps of size
    `minibatch` (no partial batch); returns the mean minibatch loss of the last pass."""
    lr, beta1, beta2, eps = settings
    params = [p for layer in layers for p in (layer.weight, layer.bias)]
    states = [_adam_state(optimizer, p) for p in params]
    if any(not s["exp_avg"].is_contiguous() or not s["exp_avg_sq"].is_contiguous() for s in states):
        for s in states:
            s["exp_avg"], s["exp_avg_sq"] = s["exp_avg"].contiguous(), s["exp_avg_sq"].contiguous()
    values = [p.detach().numpy() for p in params]
    first = [s["exp_avg"].numpy() for s in states]
    second = [s["exp_avg_sq"].numpy() for s in states]
    step = float(states[0]["step"])
    x_all = np.ascontiguousarray(inputs, dtype=np.float32)
    y_all = np.ascontiguousarray(targets, dtype=np.float32).reshape(-1)
    n = len(x_all)
    losses: list[float] = []
    for order in orders:
        x_pass, y_pass = x_all[order], y_all[order]
        losses = []
        for start in range(0, n - minibatch + 1, minibatch):
            x, y = x_pass[start : start + minibatch], y_pass[start : start + minibatch]
            grads = _mse_gradients(layers, values, x, y, losses)
            step += 1.0
            step_size = lr / (1.0 - beta1**step)
            root_correction = np.float32(np.sqrt(1.0 - beta2**step))
            for value, m, v, g in zip(values, first, second, grads, strict=True):
                m *= beta1
                m += (1.0 - beta1) * g
                v *= beta2
                v += (1.0 - beta2) * (g * g)
                value -= step_size * m / (np.sqrt(v) / root_correction + eps)
    for s in states:
        s["step"].fill_(step)
    return sum(losses) / max(1, len(losses))


def _mse_gradients(
    layers: list[_Layer], values: list[np.ndarray], x: np.ndarray, y: np.ndarray, losses: list[float]
) -> list[np.ndarray]:
    """Gradients of mean((mlp(x) - y)^2) for [W0, b0, W1, b1, ...]; appends the loss to `losses`."""
    activations = [x]
    for i, layer in enumerate(layers):
        z = activations[-1] @ values[2 * i].T
        z += values[2 * i + 1]
        if layer.activation == "tanh":
            np.tanh(z, out=z)
        elif layer.activation == "relu":
            np.maximum(z, 0.0, out=z)
        activations.append(z)
    error = activations[-1][:, 0] - y
    losses.append(float(np.dot(error, error)) / len(y))
    delta = (error * np.float32(2.0 / len(y)))[:, None]
    grads: list[np.ndarray] = [np.empty(0, np.float32)] * len(values)
    for i in range(len(layers) - 1, -1, -1):
        below = activations[i]
        grads[2 * i], grads[2 * i + 1] = delta.T @ below, delta.sum(axis=0)
        if i == 0:
            break
        delta = delta @ values[2 * i]
        if layers[i - 1].activation == "tanh":
            delta *= 1.0 - below * below
        else:
            delta *= below > 0.0
    return grads
