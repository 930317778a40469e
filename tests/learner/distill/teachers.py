"""Teachers with known weights, written as a run would leave them (policy.pt), for the distillation tests."""

from __future__ import annotations

from pathlib import Path

import torch

from pogrl.actor.core import task_layout
from pogrl.actor.tasks import make_task
from pogrl.policy.files import POLICY_FILE, save_policy
from pogrl.policy.history import HistoryLayout
from pogrl.policy.networks import PolicyNet
from pogrl.proto import PolicySpec

HIDDEN = [12]


def cartpole_layout(history_length: int = 4) -> HistoryLayout:
    return task_layout(make_task("cartpole", "1,3"), history_length)


def balancing_teacher(layout: HistoryLayout) -> PolicyNet:
    """A CartPole teacher with known weights: push towards the side the pole falls to (angle and angular velocity
    of the newest full-view frame), a few steps of a linear controller behind one tanh layer."""
    spec = PolicySpec(kind="categorical", input_dim=layout.input_dim, action_dim=2, hidden=HIDDEN, activation="tanh")
    net = PolicyNet(spec)
    first, _, head = net.body
    assert isinstance(first, torch.nn.Linear)
    assert isinstance(head, torch.nn.Linear)
    with torch.no_grad():
        first.weight.zero_()
        first.bias.zero_()
        first.weight[0, 1 + 2] = 1.0  # the pole's angle
        first.weight[0, 1 + 3] = 0.5  # its angular velocity (a full-view input: masked in the partial view)
        head.weight.zero_()
        head.bias.zero_()
        head.weight[1, 0], head.weight[0, 0] = 40.0, -40.0  # right when the pole leans right, else left
    return net


def write_teacher(run_dir: Path, net: torch.nn.Module, layout: HistoryLayout) -> Path:
    run_dir.mkdir(parents=True, exist_ok=True)
    save_policy(run_dir / POLICY_FILE, net, layout, version=7)
    return run_dir
