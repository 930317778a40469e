"""Reading back the policy a run left in its directory (`policy.pt`, written by `save_policy`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import torch
from torch import nn

from pogrl.actor.history import HistoryLayout
from pogrl.learner.artifacts import POLICY_FILE
from pogrl.learner.networks import PolicyNet, tensors_from_module
from pogrl.proto import PROTOCOL_MAJOR, PolicySpec, PolicyWeights


@dataclass(frozen=True)
class SavedPolicy:
    spec: PolicySpec  # how to rebuild the network
    layout: HistoryLayout  # how its input is laid out
    version: int  # the policy version the learner saved
    state_dict: dict[str, torch.Tensor]

    @property
    def recurrent(self) -> bool:
        return self.spec.lstm_hidden > 0

    def network(self) -> nn.Module:
        """A fresh network with the saved parameters, in eval mode (PolicyNet or RecurrentPolicyNet)."""
        net: nn.Module
        if self.recurrent:
            from pogrl.learner.ppo_lstm.networks import RecurrentPolicyNet

            net = RecurrentPolicyNet(self.spec)
        else:
            net = PolicyNet(self.spec)
        net.load_state_dict(self.state_dict)
        return net.eval()

    def weights(self, run_id: str) -> PolicyWeights:
        """The same policy as the wire message an actor receives."""
        return PolicyWeights(v=PROTOCOL_MAJOR, run_id=run_id, version=self.version, iteration=self.version,
                             spec=self.spec, tensors=tensors_from_module(self.network()))


def policy_path(run_dir: Path) -> Path:
    return run_dir / POLICY_FILE


def load_policy(path: Path) -> SavedPolicy:
    """A saved policy; a run directory stands for its `policy.pt`. ValueError when there is none."""
    if path.is_dir():
        path = policy_path(path)
    if not path.exists():
        raise ValueError(f"no policy at {path} (a run writes policy.pt when it finishes)")
    saved = torch.load(path, weights_only=False)
    try:
        spec = PolicySpec(**saved["spec"])
        layout = HistoryLayout(**saved["layout"])
        return SavedPolicy(spec, layout, int(saved["version"]), dict(saved["state_dict"]))
    except (KeyError, TypeError) as error:
        raise ValueError(f"{path} is not a saved pogrl policy: {error}") from error
