"""Files a learner leaves in the run directory: the final policy, metrics, the summary."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import torch
from torch import nn

from pogrl.actor.history import HistoryLayout
from pogrl.proto import PolicySpec

POLICY_FILE = "policy.pt"
METRICS_FILE = "metrics.jsonl"
SUMMARY_FILE = "summary.json"


def write_json_atomic(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
    os.replace(tmp, path)


def save_policy(path: Path, policy: nn.Module, layout: HistoryLayout, version: int) -> None:
    """The acting policy with what is needed to rebuild its input: spec, history layout, version."""
    tmp = path.with_suffix(".tmp")
    spec = policy.spec
    if not isinstance(spec, PolicySpec):
        raise TypeError(f"{type(policy).__name__} carries no PolicySpec")
    torch.save(
        {
            "spec": {f: getattr(spec, f) for f in spec.__struct_fields__},
            "layout": {"obs_dim": layout.obs_dim, "action_dim": layout.action_dim,
                       "discrete": layout.discrete, "length": layout.length},
            "version": version,
            "state_dict": policy.state_dict(),
        },
        tmp,
    )
    os.replace(tmp, path)


class MetricsWriter:
    """Appends one JSON line per learner iteration."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def write(self, record: dict[str, Any]) -> None:
        with self.path.open("a") as handle:
            handle.write(json.dumps(record, sort_keys=True) + "\n")

    def truncate_after(self, iteration: int) -> None:
        """Drop records of iterations after `iteration` (written before a crash, then redone)."""
        if not self.path.exists():
            return
        kept = [line for line in self.path.read_text().splitlines() if json.loads(line)["iteration"] <= iteration]
        tmp = self.path.with_suffix(".tmp")
        tmp.write_text("".join(line + "\n" for line in kept))
        os.replace(tmp, self.path)
